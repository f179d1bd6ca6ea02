"""`smaga animate`: trained avatars driven by a new motion, side by side, with no upstream stage rerun.

Reads  <root>/data/prepared/<subject>/ (poses.npz's skeleton, cameras.json, splits.json's train clips),
       <root>/data/template/<subject>/ (retargeting a mocap clip), <root>/data/graph/<subject>/ and the models
Writes <out> = animate.out or <root>/animations/<subject>/<motion>/, replaced as a whole:
       video.mp4 (the methods side by side, labelled; the truth first with ground_truth=true), motion.npz and
       motion.bvh (the driving poses), <method>/ply/, <method>/trajectories.npz (smaga.animate.outputs), animate.json;
       with ground_truth=true also truth/, renders/, metrics.json and index.html (smaga.animate.truth)
"""

from __future__ import annotations

import json
import resource
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from smaga.animate.cameras import ORBIT, CameraPath, frame_cloud
from smaga.animate.methods import load_method
from smaga.animate.motion import DriveMotion, load_motion, motion_name, template_body
from smaga.animate.outputs import MethodOutputs
from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.atomic import atomic_dir
from smaga.io.subject import Poses, PreparedSubject
from smaga.io.video import VideoWriter, labelled_row

LABELS = {"smad": "SMAD", "smad_c0": "C0", "lbs": "LBS"}


def output_folder(cfg: SmagaConfig, motion: str) -> Path:
    out = Path(cfg.animate.out) if cfg.animate.out else cfg.paths.base / "animations" / cfg.subject.name / motion
    try:  # the parent must take the temporary sibling: fail here, before minutes of simulation
        out.parent.mkdir(parents=True, exist_ok=True)
        probe = out.parent / f".{out.name}.probe"
        probe.touch()
        probe.unlink()
    except OSError as err:
        raise SmagaError(f"{out}: cannot write the animation there ({type(err).__name__}: {err.strerror})") from None
    return out


def _motion(cfg: SmagaConfig, subject: PreparedSubject, skeleton: Poses):
    """(drive, the body it is on or None, truth or None)."""
    a = cfg.animate
    if a.ground_truth:
        from smaga.animate.truth import Truth

        if a.camera == ORBIT:
            raise SmagaError("animate.camera: ground_truth=true needs a camera of cameras.json, not orbit")
        truth = Truth(subject, a, skeleton, subject.fps())
        return truth.drive, truth.body, truth
    body = None if a.motion.lower().endswith(".npz") else template_body(cfg.paths.template(subject.name), skeleton)
    drive, _ = load_motion(a, skeleton, body, cfg.synth, subject.fps())
    return drive, body, None


def _write_motion(tmp: Path, drive: DriveMotion, skeleton: Poses, body) -> None:
    """motion.npz (a pose file animate takes back) and, on the cmu_mb rig, motion.bvh (CMU joint names)."""
    np.savez(tmp / "motion.npz", joint_names=np.asarray(skeleton.joint_names), rotations=drive.rotations,
             transl=drive.transl, fps=np.float64(drive.fps), rest_frames=np.int64(drive.rest_frames))
    if body is not None and body.rig == "cmu_mb":
        from smaga.body import Motion
        from smaga.body.bvh import write_bvh

        write_bvh(tmp / "motion.bvh", Motion(list(skeleton.joint_names), drive.rotations, drive.transl, drive.fps),
                  body)


def run(cfg: SmagaConfig) -> None:
    a = cfg.animate
    a.check()
    start = time.perf_counter()
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    skeleton = subject.poses()
    names = a.model_names()
    methods = [load_method(cfg, n, subject) for n in names]  # every model loads before any simulation
    out = output_folder(cfg, motion_name(a.motion))
    drive, body, truth = _motion(cfg, subject, skeleton)
    path = CameraPath(subject, a.camera, drive.n_frames, a.margin)
    prepared_s = time.perf_counter() - start
    with atomic_dir(out) as tmp:
        _write_motion(tmp, drive, skeleton, body)
        per_method = {n: MethodOutputs(tmp / n, drive.n_frames, drive.fps, drive.rest_frames, a.ply, a.y_up)
                      for n in names}
        video = VideoWriter(tmp / "video.mp4", drive.fps, a.crf) if a.video else None
        labels = (["truth"] if truth else []) + [LABELS.get(n, n) for n in names]
        truth_out = None
        if truth is not None:
            from smaga.animate.truth import TruthWriter

            truth_out = TruthWriter(tmp, truth, skeleton, a.camera, path.fixed, names)
        streams = [m.frames(drive, skeleton) for m in methods]
        w, h = path.size
        for k in tqdm(range(drive.n_frames), desc="animate", unit="frame"):
            splats = [next(s) for s in streams]
            means = {n: s.means.detach().cpu().numpy() for n, s in zip(names, splats)}
            cloud = truth.cloud(k) if truth is not None else frame_cloud(
                list(means.values()), [s.opacities.detach().cpu().numpy() for s in splats])
            cam = path.at(k, cloud)
            vm, K = _tensors(cam)
            images = {n: s.render(vm, K, w, h, cfg.render) for n, s in zip(names, splats)}
            tiles = list(images.values())
            if truth_out is not None:
                tiles.insert(0, truth_out.frame(k, cam, images, means))
            for n, s in zip(names, splats):
                per_method[n].write(k, s)
            if video is not None:
                video.write(labelled_row(tiles, labels))
        for o in per_method.values():
            o.close()
        if video is not None:
            video.close()
        animate_s = time.perf_counter() - start - prepared_s
        doc = {"subject": subject.name, "motion": drive.source, "frames": drive.n_frames,
               "rest_frames": drive.rest_frames, "fps": drive.fps, "camera": a.camera, "methods": names,
               "size": [w, h], "ply": a.ply, "y_up": a.y_up, "seconds": {"prepare": round(prepared_s, 1),
                                                                         "frames": round(animate_s, 1)},
               "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)}
        if truth_out is not None:
            doc["metrics"] = _score(tmp, truth_out, drive, cfg, names)
        (tmp / "animate.json").write_text(json.dumps(doc, indent=1) + "\n")
    print(f"smaga animate: {drive.n_frames} frames of {drive.source} x {len(names)} method(s) -> {out} "
          f"({doc['seconds']['frames']:.0f} s, peak RSS {doc['peak_rss_mb']:.0f} MB)", file=sys.stderr)


def _tensors(cam):
    import torch

    return (torch.as_tensor(cam.w2c, dtype=torch.float32), torch.as_tensor(cam.K, dtype=torch.float32))


def _score(tmp: Path, truth_out, drive: DriveMotion, cfg: SmagaConfig, names: list[str]) -> dict:
    from smaga.animate.page import write_page
    from smaga.animate.truth import score

    subject = truth_out.close(drive.fps)
    metrics = score(subject, truth_out.renders, cfg.evaluate)
    doc = {"motion": drive.source, "frames": drive.n_frames, "scored_frames": drive.n_frames - drive.rest_frames,
           "camera": truth_out.cam, "methods": metrics}
    (tmp / "metrics.json").write_text(json.dumps(doc, indent=1) + "\n")
    write_page(tmp / "index.html", doc, [LABELS.get(n, n) for n in names], names)
    return metrics
