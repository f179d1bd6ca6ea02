"""`smaga synth` end to end: every preset writes a complete, deterministic prepared subject; the loose
presets show secondary motion and the tight control does not."""

from __future__ import annotations

import hashlib
from dataclasses import asdict

import numpy as np
import pytest

from smaga.body import load_body
from smaga.cli import run_stage
from smaga.config import compose
from smaga.io.subject import PreparedSubject
from smaga.synth.garment import make_garment
from smaga.synth.sequences import ClipPlan, simulate_sequence
from tests.helpers import REPO

PRESETS = sorted(p.stem for p in (REPO / "conf" / "subject").glob("*.yaml") if p.stem != "custom")
LOOSE = [p for p in PRESETS if p != "tight"]


def _digest(folder) -> str:
    h = hashlib.sha256()
    for f in sorted(folder.rglob("*")):
        if f.is_file() and f.name != "meta.json":  # meta.json records wall-clock seconds
            h.update(f.relative_to(folder).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()


@pytest.mark.parametrize("preset", PRESETS)
def test_tiny_synth_writes_a_complete_subject(preset, tmp_path):
    cfg = compose([f"subject={preset}", "profile=tiny", f"paths.root={tmp_path}"])
    run_stage("synth", cfg)
    s = PreparedSubject(cfg.paths.prepared(preset))
    splits, cams, poses = s.splits(), s.cameras(), s.poses()
    assert set(splits) == {"train", "test_pose", "test_view", "ood"}
    assert len(cams) == 1 + cfg.synth.n_test_views
    assert splits["test_view"].cameras == [c for c in cams if c != "cam00"]
    T = poses.rotations.shape[0]
    per_clip = cfg.synth.settle_frames + cfg.synth.blend_frames + cfg.synth.max_frames_per_clip
    assert len(splits["train"].frames) == per_clip * len(cfg.subject.motion.train)
    assert T == sum(len(splits[k].frames) for k in ("train", "test_pose", "ood"))
    gv, bv = s.gt("garment_vertices"), s.gt("body_vertices")
    assert gv.shape[0] == bv.shape[0] == T and np.isfinite(gv).all()
    # every sequence starts in the canonical rest pose: the same body at each sequence's first frame
    firsts = [q.frames[0] for k in ("train", "test_pose", "ood") for q in splits[k].sequences]
    assert np.allclose(bv[firsts], bv[0], atol=1e-6)
    # the settle and blend frames of every sequence are unscored, every clip frame scored
    rest = cfg.synth.settle_frames + cfg.synth.blend_frames
    for k in ("train", "test_pose", "ood"):
        for q in splits[k].sequences:
            assert q.unscored == q.frames[:rest] and q.scored == q.frames[rest:]
    assert set(splits["test_view"].scored) == set(splits["train"].scored) & set(splits["test_view"].frames)
    for split in splits.values():
        for cam in split.cameras:
            mask = s.mask(cam, split.frames[-1])
            assert 0.02 < mask.mean() < 0.6, f"{cam}: subject covers {mask.mean():.3f} of the image"
    # every camera crops to the subject on every frame: the training masks fill the frame's height
    assert all(c.K_frames is not None and c.K_frames.shape == (T, 3, 3) for c in cams.values())
    bench = s.meta()["benchmark"]
    assert bench["train_mask_height_min"] >= 0.65, bench
    assert (s.root / "contact_sheet.png").is_file()


def test_synth_is_deterministic(tmp_path):
    digests = []
    for run in ("a", "b"):
        cfg = compose(["subject=skirt_short", "profile=tiny", f"paths.root={tmp_path / run}"])
        run_stage("synth", cfg)
        digests.append(_digest(cfg.paths.prepared("skirt_short")))
    assert digests[0] == digests[1]


@pytest.fixture(scope="module")
def hem_motion() -> dict[str, float]:
    """Unskinned hem speed (m/s) on the same dance clip, default-profile solver settings."""
    speeds = {}
    for preset in PRESETS:
        cfg = compose([f"subject={preset}", "synth.max_frames_per_clip=45"])
        body = load_body(asdict(cfg.subject.phenotype), rig=cfg.synth.rig)
        garment = make_garment(body.rest_vertices, body.rest_joints, body.joint_names, cfg.subject.garment,
                               rings=cfg.synth.garment_rings, segments=cfg.synth.garment_segments)
        seq = simulate_sequence(ClipPlan("train", "dance_a", 1.0), body, garment, cfg.subject, cfg.synth)
        speeds[preset] = seq.unskinned_speed
    return speeds


SECONDARY_THRESHOLD = 0.15  # m/s of hem motion that skinning does not explain


@pytest.mark.parametrize("preset", LOOSE)
def test_loose_presets_swing(hem_motion, preset):
    assert hem_motion[preset] > SECONDARY_THRESHOLD, hem_motion


def test_tight_control_follows_the_body(hem_motion):
    assert hem_motion["tight"] < SECONDARY_THRESHOLD, hem_motion
    assert hem_motion["tight"] < 0.5 * min(hem_motion[p] for p in LOOSE), hem_motion
