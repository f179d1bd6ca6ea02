"""The cloth solver on the procedural body: penetration, stretch, secondary motion, settling, determinism."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml

from smaga.errors import SmagaError
from smaga.synth import cloth
from smaga.synth.cloth import edge_stretch, secondary_motion_stat, simulate
from smaga.synth.config import GarmentConfig
from smaga.synth.garment import make_garment

from .conftest import REPO_CONF, make_body, true_depth

RINGS, SEGMENTS, SUBSTEPS = 12, 32, 8


def preset(name: str) -> GarmentConfig:
    return GarmentConfig(**yaml.safe_load((REPO_CONF / f"{name}.yaml").read_text())["garment"])


def run(body, cfg: GarmentConfig):
    g = make_garment(body.vertices[0], body.joints[0], body.names, cfg, RINGS, SEGMENTS)
    return g, simulate(g, body.vertices, body.joints, body.names, body.fps, SUBSTEPS, cfg)


@pytest.fixture(scope="module")
def swing_body():
    return make_body(swing_deg=25.0)


@pytest.fixture(scope="module")
def loose(swing_body):
    return run(swing_body, preset("skirt_long"))


@pytest.fixture(scope="module")
def tight(swing_body):
    return run(swing_body, preset("tight"))


def test_no_penetration():
    """A narrow skirt on legs swinging +-40 degrees: the legs push the cloth all the time."""
    body = make_body(still_s=0.1, ramp_s=0.3, spin_s=0.9, after_s=0.1, swing_deg=40.0)
    g, X = run(body, dataclasses.replace(preset("skirt_long"), flare=1.1, preroll=0.5))
    depth = true_depth(body, X)
    assert X.shape == (len(body.vertices), len(g.vertices), 3) and X.dtype == np.float32
    assert np.mean(depth < -0.01) <= 0.01, f"{np.mean(depth < -0.01):.3%} of vertices > 1 cm inside the body"


def test_stretch_bounded(loose):
    g, X = loose
    ratio = edge_stretch(g, X)
    assert ratio.max() < 1.15 and ratio.mean() < 1.03, f"stretch max {ratio.max():.3f}, mean {ratio.mean():.4f}"


def test_secondary_motion_loose_vs_tight(swing_body, loose, tight):
    """After the spin stops, the loose hem swings on in the pelvis frame; the tethered control barely moves."""
    window = (swing_body.stop, swing_body.stop + int(0.5 * swing_body.fps))
    stats = {}
    for name, (g, X) in (("loose", loose), ("tight", tight)):
        stats[name] = secondary_motion_stat(X, swing_body.joints, swing_body.names, swing_body.fps, g.hem, *window)
    assert stats["loose"].speed > 0.2 and stats["loose"].twist_deg > 8.0, stats
    assert stats["tight"].speed < 0.1 * stats["loose"].speed, stats
    assert stats["tight"].twist_deg < 0.1 * stats["loose"].twist_deg, stats
    # Before the spin starts both garments are at rest: the statistic measures motion, not pose.
    still = secondary_motion_stat(loose[1], swing_body.joints, swing_body.names, swing_body.fps, loose[0].hem, 0, 8)
    assert still.speed < 0.01, still


def test_settles_and_hangs():
    """On a still body, without a pre-roll the drape falls and folds; with it, frame 0 is already at rest."""
    body = make_body(still_s=1.2, ramp_s=0.1, spin_s=0.0, after_s=0.0, omega=0.0)
    cfg = preset("skirt_short")
    g, X = run(body, cfg)
    speed = np.linalg.norm(np.diff(X, axis=0), axis=-1).max(axis=1) * body.fps
    assert speed.max() < 0.01, f"settled garment moves at {speed.max():.4f} m/s"
    assert X[:, g.hem, 2].mean() < X[:, g.pinned, 2].mean() - 0.8 * cfg.length
    _, X0 = run(body, dataclasses.replace(cfg, preroll=0.0))
    speed0 = np.linalg.norm(np.diff(X0, axis=0), axis=-1).max(axis=1) * body.fps
    assert speed0[:5].max() > 0.05, "without a pre-roll the built shape should still be falling into its drape"


def test_deterministic():
    body = make_body(still_s=0.1, ramp_s=0.2, spin_s=0.2, after_s=0.1, swing_deg=20.0)
    cfg = dataclasses.replace(preset("dress"), preroll=0.2)
    cloth._SETTLED.clear()
    _, a = run(body, cfg)
    cloth._SETTLED.clear()
    _, b = run(body, cfg)
    assert np.array_equal(a, b)


def test_a_reused_preroll_is_the_computed_one():
    """Every sequence starts from the same rest pose, so the preroll runs once; reusing it changes no bit."""
    body = make_body(still_s=0.1, ramp_s=0.2, spin_s=0.2, after_s=0.1, swing_deg=20.0)
    cfg = dataclasses.replace(preset("skirt_short"), preroll=0.3)
    cloth._SETTLED.clear()
    _, computed = run(body, cfg)
    assert len(cloth._SETTLED) == 1
    _, reused = run(body, cfg)
    assert len(cloth._SETTLED) == 1 and np.array_equal(computed, reused)
    _, other = run(body, dataclasses.replace(cfg, preroll=0.2))  # another setting: its own preroll
    assert len(cloth._SETTLED) == 2 and not np.array_equal(other[0], computed[0])


def test_bad_inputs(spin_body):
    cfg = preset("skirt_long")
    g = make_garment(spin_body.vertices[0], spin_body.joints[0], spin_body.names, cfg, 4, 16)
    with pytest.raises(SmagaError, match="not the rest pose"):
        simulate(g, spin_body.vertices[20:], spin_body.joints[20:], spin_body.names, 30.0, 2, cfg)
    with pytest.raises(SmagaError, match="body_joints"):
        simulate(g, spin_body.vertices, spin_body.joints[:, :3], spin_body.names, 30.0, 2, cfg)
    with pytest.raises(SmagaError, match="thickness"):
        simulate(g, spin_body.vertices, spin_body.joints, spin_body.names, 30.0, 2,
                 dataclasses.replace(cfg, thickness=0.05))
