"""`smaga evaluate` end to end on the ball subject with constructed renders."""

import json

import numpy as np
import pandas as pd
import pytest

from smaga.stages import run_stage
from smaga.errors import SmagaError
from tests.helpers.eval_workspace import STANDARD, config, exact, make_workspace


@pytest.fixture(scope="module")
def evaluated(ball_subject, tmp_path_factory):
    root = make_workspace(ball_subject, tmp_path_factory.mktemp("ws"), STANDARD)
    run_stage("evaluate", config(root))
    return root


def _metrics(root, method):
    return json.loads((root / "reports" / "metrics" / "ball" / f"{method}.json").read_text())


def test_metrics_respond_to_the_perturbation(evaluated):
    smad, lbs = _metrics(evaluated, "smad"), _metrics(evaluated, "lbs")
    assert set(smad) == {"train", "test_pose", "test_view", "ood", "protocol"}
    for split in ("train", "test_pose", "test_view", "ood"):
        s, b = smad[split], lbs[split]
        assert s["psnr"] == pytest.approx(100.0) and b["psnr"] < 40  # exact copy vs blurred and late
        assert s["psnr_person"] == pytest.approx(100.0)
        assert b["psnr_person"] < b["psnr"] - 3  # the black background no longer dilutes the error
        assert s["ssim"] == pytest.approx(1.0) and b["ssim"] < s["ssim"]
        assert s["lpips_proxy"] == pytest.approx(0.0, abs=1e-12) and b["lpips_proxy"] > 0
        assert s["motion_error"] == 0.0 and b["motion_error"] > 0 and b["motion_error_p95"] >= b["motion_error"]
        assert s["garment_error_mm"] == pytest.approx(0.0, abs=1e-3)  # centres are the gt vertices
        assert 0 < b["garment_error_mm"] <= 50.0 + 1e-3  # shifted by 5 cm: never further than that
        assert "lpips" not in s  # the lpips package is not installed here: no metric may carry its name


def test_protocol_records_the_settings(evaluated):
    proto = _metrics(evaluated, "lbs")["protocol"]
    assert proto["background"] == "black" and proto["mask_mode"] == "full" and proto["crop"] == "none"
    assert proto["resolution"] == {"cam00": [24, 24], "cam01": [24, 24]}
    assert proto["ssim"]["win_size"] == 11 and proto["ssim"]["gaussian_weights"] is True
    assert proto["libraries"]["scikit-image"][0].isdigit()
    assert proto["lpips"] == "not computed"


def test_per_frame_tables(evaluated, ball_subject):
    splits = json.loads((ball_subject / "splits.json").read_text())
    frames = pd.read_csv(evaluated / "reports" / "metrics" / "ball" / "lbs.frames.csv")
    n_images = sum(len(s["cameras"]) * sum(len(q["frames"]) for q in s["sequences"]) for s in splits.values())
    assert len(frames) == n_images
    assert list(frames.columns) == ["split", "sequence", "cam", "t", "scored", "psnr", "psnr_person", "ssim",
                                    "lpips_proxy", "motion_error"]
    # the first frame of every sequence has no predecessor: exactly those rows have no motion error
    n_sequences = sum(len(s["cameras"]) * len(s["sequences"]) for s in splits.values())
    assert frames["motion_error"].isna().sum() == n_sequences
    geometry = pd.read_csv(evaluated / "reports" / "metrics" / "ball" / "lbs.geometry.csv")
    assert len(geometry) == sum(sum(len(q["frames"]) for q in s["sequences"]) for s in splits.values())
    assert (geometry["body_error_mm"] > 0).all()
    assert frames["scored"].all() and geometry["scored"].all()  # the ball's splits.json marks none unscored


def test_per_split_plot_tables_number_the_scored_frames_of_each_split(evaluated, ball_subject):
    frames = pd.read_csv(evaluated / "reports" / "metrics" / "ball" / "lbs.frames.csv")
    for split in ("train", "test_pose", "test_view", "ood"):
        table = pd.read_csv(evaluated / "reports" / "metrics" / "ball" / f"lbs.{split}.csv")
        want = frames[(frames["split"] == split) & frames["scored"]].reset_index(drop=True)
        assert list(table["frame"]) == list(range(len(want))) and len(want) > 0
        assert list(table.columns) == ["frame", "sequence", "cam", "t", "psnr", "psnr_person", "ssim",
                                       "lpips_proxy", "motion_error"]
        for col in ("sequence", "cam", "t", "psnr", "motion_error"):
            pd.testing.assert_series_equal(table[col], want[col], check_names=False)


def test_a_plot_table_keeps_only_scored_rows_and_is_a_header_for_a_split_not_scored():
    from smaga.evaluate.stage import PLOT_COLUMNS, plot_table

    rows = [{"sequence": "a", "cam": "c", "t": t, "scored": t != 1, "psnr": 20.0 + t, "motion_error": 0.1}
            for t in range(4)]
    table = plot_table(rows)
    assert list(table["frame"]) == [0, 1, 2] and list(table["t"]) == [0, 2, 3]
    assert list(plot_table([]).columns) == PLOT_COLUMNS and len(plot_table([])) == 0


def test_tracking_sees_following_not_covering(evaluated):
    smad, lbs = _metrics(evaluated, "smad"), _metrics(evaluated, "lbs")
    for split in ("train", "test_pose", "ood"):
        # lbs's centres are the truth shifted by 5 cm: poor coverage, perfect following
        assert lbs[split]["garment_error_mm"] > 10 and lbs[split]["garment_tracking_mm"] == pytest.approx(0, abs=1e-3)
        assert smad[split]["body_tracking_mm"] == pytest.approx(0, abs=1e-3)


def test_frozen_centres_track_badly_and_unscored_frames_leave_the_means(ball_subject, tmp_path):
    root = make_workspace(ball_subject, tmp_path, {"smad": (exact, 0.0)})
    renders = root / "data" / "renders" / "ball" / "smad" / "test_pose"
    centres = np.load(renders / "centres.npy")
    np.save(renders / "centres.npy", np.broadcast_to(centres[:1], centres.shape).copy())  # frozen at frame 0
    run_stage("evaluate", config(root, "evaluate.methods=[smad]"))
    frozen = _metrics(root, "smad")["test_pose"]
    assert frozen["garment_tracking_mm"] > 1 and frozen["body_tracking_mm"] > 1
    splits_path = root / "data" / "prepared" / "ball" / "splits.json"
    splits = json.loads(splits_path.read_text())
    seq = splits["test_pose"]["sequences"][0]
    seq["unscored"] = seq["frames"][:2]
    splits_path.write_text(json.dumps(splits))
    run_stage("evaluate", config(root, "evaluate.methods=[smad]"))
    scored = _metrics(root, "smad")["test_pose"]
    assert scored["n_images"] == frozen["n_images"] - 2 * len(splits["test_pose"]["cameras"])
    geometry = pd.read_csv(root / "reports" / "metrics" / "ball" / "smad.geometry.csv")
    rows = geometry[(geometry["split"] == "test_pose") & geometry["scored"]]
    assert scored["garment_tracking_mm"] == pytest.approx(rows["garment_tracking_mm"].mean())


def test_deterministic(evaluated):
    first = (evaluated / "reports" / "metrics" / "ball" / "lbs.json").read_bytes()
    run_stage("evaluate", config(evaluated, "evaluate.methods=[lbs]"))
    assert (evaluated / "reports" / "metrics" / "ball" / "lbs.json").read_bytes() == first


def test_mask_mode_and_crop_change_the_numbers(evaluated):
    full = _metrics(evaluated, "lbs")
    out = evaluated / "masked"
    out.mkdir()
    (out / "data").symlink_to(evaluated / "data")
    run_stage("evaluate", config(out, "evaluate.methods=[lbs]", "evaluate.mask_mode=mask", "evaluate.crop=bbox"))
    masked = _metrics(out, "lbs")
    assert masked["protocol"]["mask_mode"] == "mask" and masked["protocol"]["crop"] == "bbox+4px"
    # the empty black background no longer dilutes the error
    assert masked["test_pose"]["psnr"] < full["test_pose"]["psnr"] - 3


def test_missing_method_is_one_error_and_writes_nothing(ball_subject, tmp_path):
    root = make_workspace(ball_subject, tmp_path, {"smad": (exact, 0.0)})
    with pytest.raises(SmagaError, match=r"renders/ball/lbs: renders of method 'lbs' not found"):
        run_stage("evaluate", config(root))
    assert not (root / "reports").exists()


def test_bad_centres_name_the_file(ball_subject, tmp_path):
    root = make_workspace(ball_subject, tmp_path, {"smad": (exact, 0.0)})
    np.save(root / "data" / "renders" / "ball" / "smad" / "ood" / "centres.npy", np.zeros((2, 5, 3), np.float32))
    with pytest.raises(SmagaError, match=r"smad/ood/centres.npy: shape \[2, 5, 3\], expected \[6, N>0, 3\]"):
        run_stage("evaluate", config(root, "evaluate.methods=[smad]"))
    assert not (root / "reports").exists()


def test_bad_setting_names_the_key(ball_subject, tmp_path):
    root = make_workspace(ball_subject, tmp_path, {"smad": (exact, 0.0)})
    with pytest.raises(SmagaError, match="evaluate.mask_mode"):
        run_stage("evaluate", config(root, "evaluate.methods=[smad]", "evaluate.mask_mode=inside"))


def test_progress_bars_name_the_method_and_split_on_stderr(ball_subject, tmp_path, capsys):
    root = make_workspace(ball_subject, tmp_path, {"smad": (exact, 0.0)})
    run_stage("evaluate", config(root, "evaluate.methods=[smad]"))
    out, err = capsys.readouterr()
    splits = json.loads((ball_subject / "splits.json").read_text())
    s = splits["test_pose"]
    n_images = len(s["cameras"]) * sum(len(q["frames"]) for q in s["sequences"])
    assert "evaluate smad: test_pose: 100%" in err and f"{n_images}/{n_images}" in err
    assert "evaluate smad: test_pose geometry: 100%" in err
    assert "evaluate smad" not in out  # the bars stay off stdout, which a pipe may parse
