"""A capture of several takes: the takes file, intrinsics per frame in the pose file, and `smaga export-capture`
(a prepared subject written as a capture, extracted back)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from smaga.errors import SmagaError
from smaga.extract.capture import export_capture
from smaga.extract.config import ExtractConfig
from smaga.extract.crop import Box, crop_camera
from smaga.extract.takes import read_takes, takes_frames, takes_splits
from smaga.io.subject import Camera, PreparedSubject
from tests.extract.helpers import extract, project
from tests.helpers import look_at_camera, make_ball_subject

TAKES = {"takes": [{"name": "a", "split": "train", "start": 0, "end": 4, "unscored": [0, 1]},
                   {"name": "b", "split": "test_pose", "start": 4, "end": 7},
                   {"name": "c", "split": "train", "start": 7, "end": 10, "unscored": [7]}]}


def _write(tmp: Path, doc: dict) -> Path:
    path = tmp / "takes.json"
    path.write_text(json.dumps(doc))
    return path


def test_takes_become_sequences_with_their_unscored_frames(tmp_path: Path):
    takes = read_takes(_write(tmp_path, TAKES), 10, ExtractConfig())
    train, test = takes_frames(takes, "train"), takes_frames(takes, "test_pose")
    assert train == [0, 1, 2, 3, 7, 8, 9] and test == [4, 5, 6]
    splits = takes_splits(takes, train + test)  # t runs over the train frames, then the test_pose ones
    assert [(q.name, q.frames, q.unscored) for q in splits["train"].sequences] == [("a", [0, 1, 2, 3], [0, 1]),
                                                                                    ("c", [4, 5, 6], [4])]
    assert [(q.name, q.frames, q.unscored) for q in splits["test_pose"].sequences] == [("b", [7, 8, 9], [])]


@pytest.mark.parametrize("doc, cfg, message", [
    ({"takes": [{**TAKES["takes"][0], "end": 11}]}, ExtractConfig(), "start 0 < end 11 <= 10"),
    ({"takes": [TAKES["takes"][0], {**TAKES["takes"][1], "start": 3}]}, ExtractConfig(), "overlaps"),
    ({"takes": [{**TAKES["takes"][0], "unscored": [5]}]}, ExtractConfig(), "unscored frames outside"),
    ({"takes": [TAKES["takes"][1]]}, ExtractConfig(), "no take in the train split"),
    ({"takes": [{**TAKES["takes"][0], "split": "ood"}]}, ExtractConfig(), "split 'ood'"),
    ({"sequences": []}, ExtractConfig(), "not a takes file"),
    (TAKES, ExtractConfig(holdout=0.2), "extract.holdout=0.2 conflicts"),
])
def test_a_bad_takes_file_is_a_one_line_error(doc, cfg, message, tmp_path: Path):
    with pytest.raises(SmagaError, match=message) as err:
        read_takes(_write(tmp_path, doc), 10, cfg)
    assert "\n" not in str(err.value)
    if "conflicts" not in message:
        assert str(tmp_path / "takes.json") in str(err.value)


def test_cropping_a_camera_with_intrinsics_per_frame_keeps_every_frame_consistent():
    cam = look_at_camera(np.array([0.4, -3.0, 1.2]), np.array([0.0, 0.0, 1.0]), 160)
    Ks = np.stack([cam.K * [[1 + 0.1 * t, 1, 1], [1, 1 + 0.1 * t, 1], [1, 1, 1]] + [[0, 0, 3 * t], [0, 0, -2 * t],
                                                                                      [0, 0, 0]] for t in range(3)])
    box = Box(x0=20, y0=10, w=120, h=120, out_w=60, out_h=60)
    small = crop_camera(Camera(K=Ks[0], w2c=cam.w2c, width=160, height=160, K_frames=Ks), box)
    X = np.random.default_rng(0).uniform([-0.3, -0.3, 0.6], [0.5, 0.3, 1.2], (20, 3))
    for t in range(3):
        mapped = (project(Camera(Ks[t], cam.w2c, 160, 160), X) - [box.x0, box.y0]) * np.array(box.scale)
        np.testing.assert_allclose(project(small.at(t), X), mapped, atol=1e-9)


def test_an_exported_capture_extracts_back_to_the_same_subject(tmp_path: Path):
    """Frames through H.264, masks through PNG, poses, cameras and sequences through the pose and takes files."""
    src = Path(make_ball_subject(tmp_path / "src", size=48, frames_per_seq=6, follow=True))  # K per frame
    original = PreparedSubject(src)
    cap = tmp_path / "raw" / "cap"
    summary = export_capture(src, cap, crf=0)  # lossless: the pixels must come back within the colour conversion
    index = [t for s in ("train", "test_pose") for t in original.splits()[s].frames]
    assert summary["frames"] == len(index) and sorted(p.name for p in cap.iterdir()) == [
        "cam00.mp4", "masks", "poses.npz", "takes.json"]
    s = extract(tmp_path, "cap", "extract.source=video", f"extract.input={cap / 'cam00.mp4'}",
                "extract.mask.method=files", f"extract.mask.path={cap / 'masks'}", f"extract.poses.file={cap / 'poses.npz'}",
                f"extract.takes={cap / 'takes.json'}", "extract.crop=false", "extract.resolution=0")
    assert not (s.root / "gt").exists()
    for name in ("train", "test_pose"):
        got, want = s.splits()[name], original.splits()[name]
        assert [(q.name, len(q.frames), len(q.unscored)) for q in got.sequences] == [
            (q.name, len(q.frames), len(q.unscored)) for q in want.sequences]
    for k, t in enumerate(index):
        assert np.abs(s.frame("cam00", k) - original.frame("cam00", t)).mean() < 0.02  # yuv420p chroma, 8-bit
        assert np.array_equal(s.mask("cam00", k) > 0.5, original.mask("cam00", t) >= 0.5)
    np.testing.assert_allclose(s.poses().transl, original.poses().transl[index], atol=1e-6)
    cam, ref = s.cameras()["cam00"], original.cameras()["cam00"]
    np.testing.assert_allclose(cam.Ks(list(range(len(index)))), ref.Ks(index), atol=1e-6)
    np.testing.assert_allclose(cam.w2c, ref.w2c, atol=1e-9)


def test_a_pose_file_camera_of_the_wrong_shape_is_refused(tmp_path: Path):
    from smaga.extract.smpl import user_cameras

    path = tmp_path / "poses.npz"
    np.savez(path, K=np.zeros((5, 3, 3)), w2c=np.eye(4))
    with pytest.raises(SmagaError, match=r"K \[3,3\] or \[4,3,3\]"):
        user_cameras(path, [0, 1], 4)
    np.savez(path, K=np.full((3, 3), np.nan), w2c=np.eye(4))
    with pytest.raises(SmagaError, match="NaN or inf"):
        user_cameras(path, [0], 4)
