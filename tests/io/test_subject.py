import json
import shutil

import numpy as np
import pytest

from smaga.errors import SmagaError
from smaga.io.atomic import atomic_dir
from smaga.io.subject import PreparedSubject, SubjectWriter
from tests.helpers import render_ball


def test_ball_subject_reads_back(ball_subject):
    s = PreparedSubject(ball_subject)
    cams, splits, poses = s.cameras(), s.splits(), s.poses()
    assert set(splits) == {"train", "test_pose", "test_view", "ood"}
    t = splits["train"].frames[3]
    rgb, mask = s.frame("cam00", t), s.mask("cam00", t)
    assert rgb.shape == (24, 24, 3) and mask.shape == (24, 24)
    # 8-bit quantisation is the only loss between writer and reader
    ref_rgb, ref_mask = render_ball(poses.transl[t].astype(np.float64), 0.25, cams["cam00"])
    assert np.abs(rgb - ref_rgb).max() <= 0.5 / 255 + 1e-6
    assert np.array_equal(mask, ref_mask)
    assert s.gt("garment_vertices").shape == (poses.rotations.shape[0], 100, 3)


def test_per_frame_intrinsics_read_back(follow_ball_subject):
    s = PreparedSubject(follow_ball_subject)
    cam, poses = s.cameras()["cam00"], s.poses()
    assert cam.K_frames.shape == (poses.rotations.shape[0], 3, 3)
    frames = s.splits()["train"].frames
    np.testing.assert_array_equal(cam.Ks(frames), cam.K_frames[frames])
    assert cam.at(frames[-1]).K[0, 0] > cam.at(frames[0]).K[0, 0]  # it zooms in
    for t in (frames[0], frames[-1]):
        # the frame is the ball seen by the camera as it was at t (not its fixed K)
        ref_rgb, _ = render_ball(poses.transl[t].astype(np.float64), 0.25, cam.at(t))
        assert np.abs(s.frame("cam00", t) - ref_rgb).max() <= 0.5 / 255 + 1e-6
    fixed = s.cameras()["cam01"]
    assert fixed.K_frames is None and fixed.at(3) is fixed


def test_bad_per_frame_intrinsics_name_the_file(follow_ball_subject, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(follow_ball_subject, bad)
    doc = json.loads((bad / "cameras.json").read_text())
    doc["cameras"]["cam00"]["K_frames"] = [[1.0, 0.0, 0.5]] * 3
    (bad / "cameras.json").write_text(json.dumps(doc))
    with pytest.raises(SmagaError, match=r"cameras.json: camera cam00: .*K_frames \(3, 3\)"):
        PreparedSubject(bad).cameras()
    with pytest.raises(SmagaError, match="frame 99 outside"):
        PreparedSubject(follow_ball_subject).cameras()["cam00"].at(99)


def test_missing_file_names_it(ball_subject, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(ball_subject, bad)
    (bad / "cameras.json").unlink()
    with pytest.raises(SmagaError, match="cameras.json: missing"):
        PreparedSubject(bad).cameras()
    (bad / "splits.json").write_text("{not json")
    with pytest.raises(SmagaError, match="splits.json: invalid JSON"):
        PreparedSubject(bad).splits()


def test_incomplete_subject_leaves_nothing(ball_subject, tmp_path):
    dest = tmp_path / "out"
    splits = json.loads((ball_subject / "splits.json").read_text())
    with pytest.raises(SmagaError, match="not written"):
        with atomic_dir(dest) as tmp:
            w = SubjectWriter(tmp)
            shutil.copy(ball_subject / "cameras.json", tmp)
            (tmp / "splits.json").write_text(json.dumps(splits))
            w.close()
    assert not dest.exists() and list(tmp_path.iterdir()) == []
