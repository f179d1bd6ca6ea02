"""`smaga export-capture`: a prepared subject written the way a capture arrives, for extract's round trip.

The training camera's frames as an H.264 mp4 (imageio-ffmpeg), the masks as a PNG folder, a pose file in the
prepared arrays' form with the camera (K per frame when the camera follows the subject, w2c), and a takes file
that keeps the subject's sequences, splits and unscored frames. `gt/` is not exported: extracting the capture
(`extract.source=video`) gives a subject without ground truth, whose run can be compared with the original's.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from smaga.errors import SmagaError
from smaga.io.atomic import atomic_dir
from smaga.io.images import write_image
from smaga.io.subject import PreparedSubject
from smaga.io.video import VideoWriter

SPLITS = ("train", "test_pose")  # the splits of the training camera a monocular capture holds


def export_capture(subject_dir: Path, out: Path, crf: int = 12) -> dict:
    """Write cam00.mp4, masks/, poses.npz and takes.json of a prepared subject under `out` (atomically).

    Returns a summary: frames, takes, size, fps.
    """
    subject = PreparedSubject(subject_dir)
    splits, cam = subject.splits(), subject.cameras().get("cam00")
    if cam is None or "train" not in splits:
        raise SmagaError(f"{subject_dir}: no cam00 or no train split to export")
    takes, index = [], []
    for name in SPLITS:
        for seq in splits[name].sequences if name in splits else []:
            start = len(index)
            index += seq.frames
            takes.append({"name": seq.name, "split": name, "start": start, "end": len(index),
                          "unscored": [start + seq.frames.index(t) for t in seq.unscored]})
    poses = subject.poses()
    K = cam.Ks(index) if cam.K_frames is not None else cam.K
    with atomic_dir(out) as tmp:
        with VideoWriter(tmp / "cam00.mp4", subject.fps(), crf) as video:  # streamed: one frame in memory
            for t in index:
                video.write(subject.frame("cam00", t))
        (tmp / "masks").mkdir()
        for i, t in enumerate(index):
            # binary, as a segmentation tool gives them (the prepared masks are anti-aliased)
            write_image(tmp / "masks" / f"{i:05d}.png", (subject.mask("cam00", t) >= 0.5).astype(np.float32))
        np.savez(tmp / "poses.npz", joint_names=np.asarray(poses.joint_names), parents=poses.parents,
                 rest_joints=poses.rest_joints, rotations=poses.rotations[index], transl=poses.transl[index],
                 K=K, w2c=cam.w2c)
        (tmp / "takes.json").write_text(json.dumps({"takes": takes}, indent=1))
    return {"frames": len(index), "takes": len(takes), "size": [cam.width, cam.height], "fps": subject.fps()}


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="smaga export-capture", description=__doc__.splitlines()[0])
    p.add_argument("subject", type=Path, help="a prepared subject folder (data/prepared/<name>)")
    p.add_argument("out", type=Path, help="the capture folder to write (replaced as a whole)")
    p.add_argument("--crf", type=int, default=12, help="x264 constant rate factor (0 = lossless; default 12)")
    args = p.parse_args(argv)
    summary = export_capture(args.subject, args.out, args.crf)
    print(json.dumps(summary))
