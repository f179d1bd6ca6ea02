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

from smaga.body import BodyModel, load_body
from smaga.config import SmagaConfig
from smaga.io.atomic import atomic_dir
from smaga.io.subject import Camera, Poses, Sequence, Split, SubjectWriter
from smaga.scene import SKIN_COLOR, Mesh, Texture, render_meshes
from smaga.synth.cameras import frame_cameras
from smaga.synth.contact_sheet import write_contact_sheet
from smaga.synth.garment import Garment, make_garment
from smaga.synth.sequences import SimSequence, plan_clips, simulate_sequence, summary

GARMENT_TEXTURE = Texture("checker", color_a=(0.80, 0.20, 0.15), color_b=(0.95, 0.85, 0.55), frequency=6.0)


def make_splits(seqs: list[SimSequence], offsets: list[int], n_views: int, stride: int) -> dict[str, Split]:
    """Frame indices per split on the global timeline; test_view = every `stride`-th train frame, held-out cams."""
    by_split: dict[str, list[Sequence]] = {"train": [], "test_pose": [], "ood": []}
    for seq, t0 in zip(seqs, offsets):
        by_split[seq.plan.split].append(Sequence(seq.plan.name, list(range(t0, t0 + seq.motion.num_frames))))
    held_out = [f"cam{k:02d}" for k in range(1, n_views)]
    test_view = [Sequence(s.name, s.frames[::stride]) for s in by_split["train"]]
    return {
        "train": Split(["cam00"], by_split["train"]),
        "test_pose": Split(["cam00"], by_split["test_pose"]),
        "test_view": Split(held_out, test_view),
        "ood": Split(["cam00"], by_split["ood"]),
    }


def render_frame(body: BodyModel, garment: Garment, body_v: np.ndarray, garment_v: np.ndarray, cam: Camera,
                 ssaa: int) -> tuple[np.ndarray, np.ndarray]:
    skin = np.broadcast_to(np.asarray(SKIN_COLOR, np.float32), body_v.shape)
    meshes = [Mesh(body_v, body.faces, colors=skin), Mesh(garment_v, garment.faces, uv=garment.uv, material=0)]
    return render_meshes(meshes, cam, materials=[GARMENT_TEXTURE], ssaa=ssaa)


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
    plans = plan_clips(subject)
    seqs = [simulate_sequence(p, body, garment, subject, sc) for p in tqdm(plans, desc="simulate", unit="clip")]
    offsets = np.cumsum([0] + [s.motion.num_frames for s in seqs])[:-1].tolist()
    body_v = np.concatenate([s.body_vertices for s in seqs])
    garment_v = np.concatenate([s.garment_vertices for s in seqs])
    n_views = 1 + sc.n_test_views
    cloud = np.concatenate([body_v[::3, ::7].reshape(-1, 3), garment_v[::3].reshape(-1, 3)])
    cams = frame_cameras(cloud, n_views, sc.resolution, margin=sc.margin)
    splits = make_splits(seqs, offsets, n_views, sc.test_view_stride)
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
        kept = {}
        for cam, t in tqdm(jobs, desc="render", unit="img"):
            rgb, mask = render_frame(body, garment, body_v[t], garment_v[t], cams[cam], sc.ssaa)
            w.frame(cam, t, rgb, mask)
            if (cam, t) in shown:
                kept[(cam, t)] = rgb
        w.gt(body_vertices=body_v, body_faces=body.faces, garment_vertices=garment_v,
             garment_faces=garment.faces, skinning_weights=body.weights)
        write_contact_sheet(tmp / "contact_sheet.png", contact_tiles(splits, kept), columns=3)
        w.meta({
            "generator": "smaga synth", "subject": asdict(subject), "synth": asdict(sc), "seed": cfg.seed,
            "sequences": [summary(s) for s in seqs], "body_vertices": int(body_v.shape[1]),
            "garment_vertices": int(garment_v.shape[1]), "frames": int(len(body_v)),
        })
        w.close()
    # timings go to the log, not meta.json: a file of the output that changes on every run would give the
    # prepared folder a new DVC hash and rerun every stage after it on identical frames
    print(f"synth: {subject.name}: {len(body_v)} frames, simulated in {sim_s:.1f} s, "
          f"{time.perf_counter() - start:.1f} s in all", file=sys.stderr)
