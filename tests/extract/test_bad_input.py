"""Bad input: a one-line error naming the file and the problem, exit code 2 on the CLI, nothing written."""

import subprocess

import numpy as np
import pytest

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.extract.config import MaskConfig
from smaga.extract.masking import clean
from smaga.extract.stage import run
from smaga.io.images import write_image
from tests.helpers import REPO
from tests.extract.test_datasets import write_people_snapshot
from tests.extract.test_video_images import prepared_pose_file


def _run(tmp, *overrides):
    cfg = compose(["subject=custom", "subject.name=bad", f"paths.root={tmp / 'out'}", "extract.allow_pickle=true",
                   *overrides])
    run(cfg)


def _folder(tmp, n=3, empty_at=None):
    (tmp / "img").mkdir()
    (tmp / "msk").mkdir()
    for i in range(n):
        rgb = np.zeros((16, 16, 3))
        rgb[4:12, 4:12] = 0.8
        write_image(tmp / "img" / f"{i:02d}.png", rgb)
        write_image(tmp / "msk" / f"{i:02d}.png", (rgb[..., 0] > 0) * (i != empty_at))
    return ["extract.source=images", f"extract.input={tmp / 'img'}", "extract.mask.method=files",
            f"extract.mask.path={tmp / 'msk'}", f"extract.poses.file={prepared_pose_file(tmp / 'p.npz', n)}"]


def test_cli_missing_folder_exit_2_one_line(tmp_path):
    out = tmp_path / "out"
    r = subprocess.run([str(REPO / ".venv/bin/smaga"), "extract", "subject=custom", "subject.name=x",
                        f"paths.root={out}", "extract.source=images", f"extract.input={tmp_path / 'nope'}"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{tmp_path / 'nope'}: image folder not found" in lines[0], r.stderr
    assert not out.exists()


@pytest.mark.parametrize("case, pattern", [
    ("unreadable", r"01.png: cannot read image"),
    ("pose_count", r"p.npz: 2 pose rows but the input has 3 frames"),
    ("empty_mask", r"msk/02.png: empty mask"),
    ("unknown", r"extract.source='kinect': unknown layout; known: video, images"),
    ("no_model", r"extract.poses.smpl_model is empty.*smpl.is.tue.mpg.de"),
    ("bad_model", r"nomodel.pkl: SMPL model file not found"),
    ("synthetic_subject", r"subject.kind='synthetic'.*use subject=custom"),
])
def test_bad_input_names_file_and_writes_nothing(tmp_path, case, pattern):
    args = _folder(tmp_path, empty_at=2 if case == "empty_mask" else None)
    if case == "unreadable":
        (tmp_path / "img" / "01.png").write_bytes(b"\x89PNG not really")
    if case == "pose_count":
        prepared_pose_file(tmp_path / "p.npz", 2)
    if case == "unknown":
        args[0] = "extract.source=kinect"
    if case in ("no_model", "bad_model"):
        write_people_snapshot(tmp_path / "male-9-casual", 2)
        args = ["extract.source=people_snapshot", f"extract.input={tmp_path / 'male-9-casual'}", "extract.split=custom"]
        if case == "bad_model":
            args.append(f"extract.poses.smpl_model={tmp_path / 'nomodel.pkl'}")
    with pytest.raises(SmagaError, match=pattern) as err:
        if case == "synthetic_subject":
            run(compose([f"paths.root={tmp_path / 'out'}", *args]))
        else:
            _run(tmp_path, *args)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").rglob("*.png"))


def test_clean_removes_speckle_and_fills_holes():
    m = np.zeros((40, 40), bool)
    m[10:30, 10:30] = True
    m[18:21, 18:21] = False  # a 9 px hole
    m[2, 2] = m[35, 5] = True  # speckle
    got = clean(m, MaskConfig(open_radius=0, close_radius=0, min_object_area=4, max_hole_area=16))
    assert got[19, 19] and not got[2, 2] and not got[35, 5] and got.sum() == 400


def _video(tmp, n=3):
    import imageio_ffmpeg

    (tmp / "msk").mkdir()
    w = imageio_ffmpeg.write_frames(str(tmp / "clip.mp4"), (16, 16), fps=25.0, macro_block_size=16)
    w.send(None)
    for i in range(n):
        rgb = np.zeros((16, 16, 3))
        rgb[4:12, 4:12] = 0.8
        w.send(np.ascontiguousarray((rgb * 255).astype(np.uint8)))
        write_image(tmp / "msk" / f"{i:02d}.png", rgb[..., 0] > 0)
    w.close()
    return ["extract.source=video", f"extract.input={tmp / 'clip.mp4'}", "extract.mask.method=files",
            f"extract.mask.path={tmp / 'msk'}", f"extract.poses.file={prepared_pose_file(tmp / 'p.npz', n)}"]


@pytest.mark.parametrize("case, pattern", [
    ("undecodable", r"clip.mp4: cannot decode video"),
    ("no_mask_folder", r"nomasks"),
    ("pose_rows", r"p.npz: 5 pose rows but the input has 3 frames"),
])
def test_a_bad_capture_names_its_file_and_writes_nothing(tmp_path, case, pattern):
    args = _video(tmp_path)
    if case == "undecodable":
        (tmp_path / "clip.mp4").write_bytes(b"\x00\x00\x00\x18ftypmp42 and then nothing")
    if case == "no_mask_folder":
        args[3] = f"extract.mask.path={tmp_path / 'nomasks'}"
    if case == "pose_rows":
        prepared_pose_file(tmp_path / "p.npz", 5)
    with pytest.raises(SmagaError, match=pattern) as err:
        _run(tmp_path, *args)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "out" / "data" / "prepared").exists() or not any((tmp_path / "out" / "data" / "prepared").iterdir())


def test_the_capture_used_above_extracts_when_nothing_is_wrong(tmp_path):
    _run(tmp_path, *_video(tmp_path))
    assert (tmp_path / "out" / "data" / "prepared" / "bad" / "splits.json").is_file()


@pytest.mark.parametrize("source, extra", [("zju_mocap", []), ("dress4d", []),
                                           ("people_snapshot", ["extract.poses.smpl_model=/x/SMPL_NEUTRAL.pkl"])])
def test_pickles_are_read_only_when_allowed(tmp_path, source, extra):
    """Checked before any file is opened: the input need not even exist for the refusal."""
    cfg = compose(["subject=custom", "subject.name=p", f"paths.root={tmp_path / 'out'}", f"extract.source={source}",
                   f"extract.input={tmp_path / 'in'}", *extra])
    with pytest.raises(SmagaError, match="unpickles them, which can run code; set extract.allow_pickle=true") as err:
        run(cfg)
    assert "\n" not in str(err.value) and not (tmp_path / "out").exists()
