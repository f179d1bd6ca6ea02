import numpy as np
import pytest

from smaga.errors import SmagaError
from smaga.extract.config import ExtractConfig
from smaga.extract.stage import read_source
from tests.extract.helpers import extract, reprojection_error
from tests.extract.layouts import fake_smpl_model, fk, model_rest_joints, render, ring_cameras, write_zju


@pytest.fixture(scope="module")
def zju(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("zju")
    cams = ring_cameras(23, 16)
    n = 5
    gt = write_zju(tmp / "CoreView_377", cams, n, {0: list(range(n)), **{c: [0] for c in range(1, 23)}})
    return tmp, cams, gt, fake_smpl_model(tmp / "SMPL_NEUTRAL.pkl")


def test_humannerf_preset_recovers_everything(zju, tmp_path):
    tmp, cams, gt, model = zju
    s = extract(tmp_path, "zju", "extract.source=zju_mocap", f"extract.input={tmp / 'CoreView_377'}",
                "extract.crop=false", "extract.resolution=0", f"extract.poses.smpl_model={model}")
    splits, got = s.splits(), s.cameras()
    assert splits["train"].frames == list(range(5)) and splits["test_view"].cameras == [f"cam{k:02d}" for k in range(1, 23)]
    assert splits["test_view"].frames == [0]
    errs = [reprojection_error(cams[k], got[f"cam{k:02d}"]) for k in range(23)]
    assert max(errs) < 1e-6  # mm -> m conversion exact; the bar is 0.5 px
    for t in range(5):
        rgb, mask = render(cams[0], gt["centres"][t])
        assert np.abs(s.frame("cam00", t) - rgb).max() <= 0.5 / 255 + 1e-6
        assert np.array_equal(s.mask("cam00", t), mask)
    rgb, mask = render(cams[22], gt["centres"][0])
    assert np.array_equal(s.mask("cam22", 0), mask)
    p = s.poses()
    J = model_rest_joints(model, gt["betas"])
    assert np.allclose(p.rest_joints, J, atol=1e-5)
    ours = fk(p.rotations.astype(np.float64), J, p.transl.astype(np.float64))
    theirs = fk(gt["poses"].reshape(5, 24, 3), J, np.zeros((5, 3)), gt["Rh"], gt["Th"])
    assert np.abs(ours - theirs).max() < 1e-5
    assert np.allclose(p.rotations[:, 1:], gt["poses"].reshape(5, 24, 3)[:, 1:], atol=1e-6)
    q = (s.root / "mask_quality.json").read_text()
    assert '"flicker_mean"' in q


def test_instant_nvr_preset_frames_and_cameras(tmp_path):
    cams = ring_cameras(23, 8)
    write_zju(tmp_path / "zju", cams, 500, {c: [0] for c in range(23)})
    raw = read_source(ExtractConfig(source="zju_mocap", input=str(tmp_path / "zju"), split="instant_nvr"))
    assert raw.input_index == list(range(0, 500, 5)) and len(raw.input_index) == 100
    assert reprojection_error(cams[3], raw.cameras["cam00"]) < 1e-6
    assert raw.splits["test_view"].frames == list(range(0, 100, 30))
    assert raw.images["cam01"][30].label.endswith("Camera_B1/000150.png")
    with pytest.raises(SmagaError, match="conflicts with split preset 'instant_nvr'"):
        read_source(ExtractConfig(source="zju_mocap", input=str(tmp_path / "zju"), split="instant_nvr", stride=2))


def test_wrong_camera_count_and_missing_params(tmp_path):
    write_zju(tmp_path / "few", ring_cameras(20, 8), 3, {})
    with pytest.raises(SmagaError, match=r"annots.npy: wrong camera count: 20 cameras.*needs 23"):
        read_source(ExtractConfig(source="zju_mocap", input=str(tmp_path / "few")))
    write_zju(tmp_path / "nopar", ring_cameras(23, 8), 3, {c: [0] for c in range(23)})
    (tmp_path / "nopar" / "new_params" / "2.npy").unlink()
    with pytest.raises(SmagaError, match=r"new_params/2.npy: missing SMPL parameters.*count mismatch"):
        read_source(ExtractConfig(source="zju_mocap", input=str(tmp_path / "nopar")))
    with pytest.raises(SmagaError, match=r"annots.npy: missing; .* not a ZJU-MoCap"):
        read_source(ExtractConfig(source="zju_mocap", input=str(tmp_path)))
