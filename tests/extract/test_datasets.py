"""PeopleSnapshot (InstantAvatar layout) and 4D-Dress (PyTorch3D cameras) fixtures round-trip exactly."""

import pickle

import numpy as np
import pytest

from smaga.errors import SmagaError
from smaga.extract.config import ExtractConfig
from smaga.extract.stage import read_source
from smaga.io.images import write_image
from tests.extract.helpers import extract, reprojection_error
from tests.extract.layouts import ball_centres, fake_smpl_model, model_rest_joints, render, ring_cameras


def opencv_to_pytorch3d(cam):
    """PyTorch3D's own `cameras_from_opencv_projection`, written out (the reader must invert it)."""
    H, W = cam.height, cam.width
    s = min(H, W) / 2
    R, t = cam.w2c[:3, :3], cam.w2c[:3, 3]
    R3, T3 = R.T.copy(), t.copy()
    R3[:, :2] *= -1
    T3[:2] *= -1
    f = np.array([cam.K[0, 0], cam.K[1, 1]]) / s
    p = -(cam.K[:2, 2] - np.array([W / 2, H / 2])) / s
    return {"R": R3, "T": T3, "focal_length": f, "principal_point": p, "image_size": np.array([H, W])}


def write_people_snapshot(root, n, seed=0):
    rng = np.random.default_rng(seed)
    cam = ring_cameras(1, 20)[0]
    (root / "images").mkdir(parents=True)
    (root / "masks").mkdir()
    centres = ball_centres(n)
    for i in range(n):
        rgb, mask = render(cam, centres[i])
        write_image(root / "images" / f"image_{i:04d}.png", rgb)
        np.save(root / "masks" / f"mask_{i:04d}.npy", mask.astype(np.uint8))
    np.savez(root / "cameras.npz", intrinsic=cam.K, extrinsic=cam.w2c, height=cam.height, width=cam.width)
    gt = {"betas": rng.normal(size=(1, 10)), "thetas": rng.normal(size=(n, 72)) * 0.3, "transl": rng.normal(size=(n, 3))}
    np.savez(root / "poses.npz", **gt)
    return cam, centres, gt


def test_people_snapshot_custom_split(tmp_path):
    cam, centres, gt = write_people_snapshot(tmp_path / "male-9-casual", 6)
    model = fake_smpl_model(tmp_path / "m.pkl")
    s = extract(tmp_path, "ps", "extract.source=people_snapshot", f"extract.input={tmp_path / 'male-9-casual'}",
                "extract.split=custom", "extract.stride=2", "extract.holdout=0.34", "extract.crop=false",
                "extract.resolution=0", f"extract.poses.smpl_model={model}")
    sp = s.splits()
    assert sp["train"].frames == [0, 1] and sp["test_pose"].frames == [2]  # input frames 0, 2 | 4
    p = s.poses()
    assert np.allclose(p.rotations.reshape(3, 72), gt["thetas"][[0, 2, 4]], atol=1e-6)
    assert np.allclose(p.transl, gt["transl"][[0, 2, 4]], atol=1e-6)
    assert np.allclose(p.rest_joints, model_rest_joints(model, gt["betas"][0]), atol=1e-5)
    assert reprojection_error(cam, s.cameras()["cam00"]) < 1e-6
    rgb, mask = render(cam, centres[4])
    assert np.abs(s.frame("cam00", 2) - rgb).max() <= 0.5 / 255 + 1e-6 and np.array_equal(s.mask("cam00", 2), mask)


def test_people_snapshot_preset_and_count_mismatch(tmp_path):
    write_people_snapshot(tmp_path / "male-9-casual", 4)
    with pytest.raises(SmagaError, match="no instant_avatar split for subject 'male-9-casual'"):
        read_source(ExtractConfig(source="people_snapshot", input=str(tmp_path / "male-9-casual")))
    np.savez(tmp_path / "male-9-casual" / "poses.npz", betas=np.zeros(10), thetas=np.zeros((3, 72)),
             transl=np.zeros((3, 3)))
    with pytest.raises(SmagaError, match=r"poses.npz: 3 pose rows but 4 frames .*count mismatch"):
        read_source(ExtractConfig(source="people_snapshot", input=str(tmp_path / "male-9-casual"), split="custom"))


def write_dress4d(root, n, seed=0):
    rng = np.random.default_rng(seed)
    cams = ring_cameras(3, 16, width=22)
    ids = ["0004", "0028", "0052"]
    centres = ball_centres(n)
    cap = root / "Capture"
    entries = {}
    for k, (cid, cam) in enumerate(zip(ids, cams)):
        (cap / cid / "images").mkdir(parents=True)
        (cap / cid / "masks").mkdir()
        # the release's OpenCV form for one camera, PyTorch3D's for the others
        entries[cid] = ({"intrinsics": cam.K, "extrinsics": cam.w2c[:3]} if k == 2 else opencv_to_pytorch3d(cam))
        for i in range(n):
            rgb, mask = render(cam, centres[i])
            write_image(cap / cid / "images" / f"capture-f{i + 11:05d}.png", rgb)
            write_image(cap / cid / "masks" / f"mask-f{i + 11:05d}.png", mask)
    with open(cap / "cameras.pkl", "wb") as f:
        pickle.dump(entries, f)
    (root / "SMPL").mkdir()
    gt = {"global_orient": rng.normal(size=(n, 3)), "body_pose": rng.normal(size=(n, 69)) * 0.2,
          "transl": rng.normal(size=(n, 3)), "betas": rng.normal(size=10)}
    for i in range(n):
        with open(root / "SMPL" / f"mesh-f{i + 11:05d}_smpl.pkl", "wb") as f:
            pickle.dump({k: (v if k == "betas" else v[i]) for k, v in gt.items()}, f)
    return cams, centres, gt


def test_dress4d_pytorch3d_cameras(tmp_path):
    cams, centres, gt = write_dress4d(tmp_path / "Take1", 4)
    model = fake_smpl_model(tmp_path / "m.pkl")
    s = extract(tmp_path, "d4", "extract.source=dress4d", f"extract.input={tmp_path / 'Take1'}",
                "extract.camera=0028", "extract.test_view_every=2", "extract.crop=false", "extract.resolution=0",
                f"extract.poses.smpl_model={model}")
    got = s.cameras()
    errs = {k: reprojection_error(cams[j], got[k]) for k, j in (("cam00", 1), ("cam01", 0), ("cam02", 2))}
    assert max(errs.values()) < 1e-6, errs
    assert s.splits()["test_view"].frames == [0, 2]
    rgb, mask = render(cams[0], centres[2])
    assert np.abs(s.frame("cam01", 2) - rgb).max() <= 0.5 / 255 + 1e-6 and np.array_equal(s.mask("cam01", 2), mask)
    p = s.poses()
    assert np.allclose(p.rotations[:, 0], gt["global_orient"], atol=1e-6)
    assert np.allclose(p.rotations[:, 1:].reshape(4, 69), gt["body_pose"], atol=1e-6)
    assert np.allclose(p.transl, gt["transl"], atol=1e-6)


def test_dress4d_wrong_camera_count(tmp_path):
    write_dress4d(tmp_path / "Take1", 1)
    with open(tmp_path / "Take1" / "Capture" / "cameras.pkl", "rb") as f:
        entries = pickle.load(f)
    del entries["0052"]
    with open(tmp_path / "Take1" / "Capture" / "cameras.pkl", "wb") as f:
        pickle.dump(entries, f)
    with pytest.raises(SmagaError, match=r"cameras.pkl: wrong camera count: cameras \['0004', '0028'\] but camera "
                                         r"folders \['0004', '0028', '0052'\]"):
        read_source(ExtractConfig(source="dress4d", input=str(tmp_path / "Take1")))
