"""`smaga synth`: a subject preset -> a complete prepared subject with 3D ground truth.

The body (anny), the motion (real mocap) and the garment (XPBD) are simulated per sequence; one timeline
concatenates the sequences; a mesh rasterizer (not the Gaussian renderer: no inverse crime) renders every
split from its cameras.
"""

from __future__ import annotations

import sys
import time
from dataclasses import asdict

import numpy as np
from tqdm import tqdm

from smaga.body import load_body
from smaga.config import SmagaConfig
from smaga.io.atomic import atomic_dir
from smaga.io.subject import Poses, Sequence, Split, SubjectWriter
from smaga.synth.cameras import follow_cameras, frame_cameras
from smaga.synth.contact_sheet import write_contact_sheet
from smaga.synth.frames import body_uv, render_frame
from smaga.synth.garment import make_garment
from smaga.synth.sequences import SimSequence, plan_clips, simulate_sequence, summary

def make_splits(seqs: list[SimSequence], offsets: list[int], n_views: int, stride: int, rest: int) -> dict[str, Split]:
    """Frame indices per split on the global timeline; test_view = every `stride`-th train frame, held-out cams.

    The first `rest` frames of every sequence (its settle and blend frames) are unscored.
    """
    by_split: dict[str, list[Sequence]] = {"train": [], "test_pose": [], "ood": []}
    for seq, t0 in zip(seqs, offsets):
        frames = list(range(t0, t0 + seq.motion.num_frames))
        by_split[seq.plan.split].append(Sequence(seq.plan.name, frames, frames[:rest]))
    held_out = [f"cam{k:02d}" for k in range(1, n_views)]
    test_view = [Sequence(s.name, s.frames[::stride], [t for t in s.frames[::stride] if t in s.unscored])
                 for s in by_split["train"]]
    return {
        "train": Split(["cam00"], by_split["train"]),
        "test_pose": Split(["cam00"], by_split["test_pose"]),
        "test_view": Split(held_out, test_view),
        "ood": Split(["cam00"], by_split["ood"]),
    }


def mask_height(mask: np.ndarray) -> float:
    """The fraction of the image height the subject spans: rows holding any mask pixel above 0.5."""
    rows = np.flatnonzero((np.asarray(mask) > 0.5).any(axis=1))
    return float((rows[-1] - rows[0] + 1) / mask.shape[0]) if len(rows) else 0.0


def benchmark_stats(splits: dict[str, Split], seqs: list[SimSequence], heights: dict[int, float]) -> dict:
    """What the benchmark offers a method (meta.json's "benchmark"): the framing of the training frames (mask
    height over image height, from the rendered masks) and the scored (moving) frames and clips per split."""
    train = splits["train"]
    clips = {k: sorted({s.plan.spec for s in seqs if s.plan.split == k}) for k in ("train", "test_pose", "ood")}
    return {
        "train_mask_height_min": min(heights[t] for t in train.frames),
        "train_mask_height_mean": float(np.mean([heights[t] for t in train.frames])),
        "scored_frames": {k: len(splits[k].scored) for k in ("train", "test_pose", "ood")},
        "clips": clips,
    }


def contact_tiles(splits: dict[str, Split], frames: dict[tuple[str, int], np.ndarray]) -> list[tuple[str, np.ndarray]]:
    """Three frames (start, middle, end) of the first sequence of each split, from its first camera."""
    tiles = []
    for name, split in splits.items():
        seq, cam = split.sequences[0], split.cameras[0]
        for t in (seq.frames[0], seq.frames[len(seq.frames) // 2], seq.frames[-1]):
            tiles.append((f"{name} {cam} t={t}", frames[(cam, t)]))
    return tiles


def run(cfg: SmagaConfig) -> None:
    subject, sc = cfg.subject, cfg.synth
    start = time.perf_counter()
    body = load_body(asdict(subject.phenotype), rig=sc.rig)
    garment = make_garment(body.rest_vertices, body.rest_joints, body.joint_names, subject.garment,
                           rings=sc.garment_rings, segments=sc.garment_segments)
    plans = plan_clips(subject, sc)
    seqs = [simulate_sequence(p, body, garment, subject, sc) for p in tqdm(plans, desc="simulate", unit="clip")]
    offsets = np.cumsum([0] + [s.motion.num_frames for s in seqs])[:-1].tolist()
    body_v = np.concatenate([s.body_vertices for s in seqs])
    garment_v = np.concatenate([s.garment_vertices for s in seqs])
    n_views = 1 + sc.n_test_views
    cloud = np.concatenate([body_v[::3, ::7].reshape(-1, 3), garment_v[::3].reshape(-1, 3)])
    cams = frame_cameras(cloud, n_views, sc.resolution, margin=sc.margin)
    if sc.follow:
        cams = follow_cameras(cams, [body_v, garment_v], sc.margin)
    splits = make_splits(seqs, offsets, n_views, sc.test_view_stride, sc.settle_frames + sc.blend_frames)
    sim_s = time.perf_counter() - start

    dest = cfg.paths.prepared(subject.name)
    dest.parent.mkdir(parents=True, exist_ok=True)
    with atomic_dir(dest) as tmp:
        w = SubjectWriter(tmp)
        w.cameras(cams, fps=sc.fps)
        w.poses(Poses(body.joint_names, body.parents, body.rest_joints,
                      np.concatenate([s.motion.rotations for s in seqs]), np.concatenate([s.motion.transl for s in seqs])))
        w.splits(splits)
        jobs = sorted({(c, t) for s in splits.values() for c in s.cameras for t in s.frames})
        shown = {(s.cameras[0], t) for s in splits.values() for q in s.sequences[:1] for t in q.frames}
        kept, heights, uv = {}, {}, body_uv(body.rest_vertices)
        for cam, t in tqdm(jobs, desc="render", unit="img"):
            rgb, mask = render_frame(body, uv, garment, body_v[t], garment_v[t], cams[cam].at(t), sc.ssaa)
            w.frame(cam, t, rgb, mask)
            if (cam, t) in shown:
                kept[(cam, t)] = rgb
            if cam == "cam00":
                heights[t] = mask_height(mask)
        w.gt(body_vertices=body_v, body_faces=body.faces, garment_vertices=garment_v,
             garment_faces=garment.faces, skinning_weights=body.weights)
        write_contact_sheet(tmp / "contact_sheet.png", contact_tiles(splits, kept), columns=3)
        w.meta({
            "generator": "smaga synth", "subject": asdict(subject), "synth": asdict(sc), "seed": cfg.seed,
            "sequences": [summary(s) for s in seqs], "body_vertices": int(body_v.shape[1]),
            "garment_vertices": int(garment_v.shape[1]), "frames": int(len(body_v)),
            "benchmark": benchmark_stats(splits, seqs, heights),
        })
        w.close()
    # timings go to the log, not meta.json: a file of the output that changes on every run would give the
    # prepared folder a new DVC hash and rerun every stage after it on identical frames
    print(f"synth: {subject.name}: {len(body_v)} frames, simulated in {sim_s:.1f} s, "
          f"{time.perf_counter() - start:.1f} s in all", file=sys.stderr)
