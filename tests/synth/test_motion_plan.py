"""The benchmark's motion: held-out clips appear in training in no form; augmentation stays in training."""

from __future__ import annotations

import pytest

from smaga.config import ConfigError, compose
from smaga.synth.config import clip_stem
from smaga.synth.sequences import plan_clips
from tests.helpers import REPO

PRESETS = sorted(p.stem for p in (REPO / "conf" / "subject").glob("*.yaml") if p.stem != "custom")


@pytest.mark.parametrize("preset", PRESETS)
def test_every_preset_holds_out_new_motion_and_trains_on_five_clips(preset):
    cfg = compose([f"subject={preset}"])
    plans = plan_clips(cfg.subject, cfg.synth)
    train = {clip_stem(p.spec) for p in plans if p.split == "train"}
    held_out = {clip_stem(p.spec) for p in plans if p.split in ("test_pose", "ood")}
    assert len(train) >= 5 and not train & held_out
    assert len({p.spec for p in plans if p.split == "test_pose"}) >= 2
    # augmented copies (retimed, mirrored) are training sequences only
    assert all(p.split == "train" for p in plans if p.mirrored)
    assert all(p.speed == 1.0 for p in plans if p.split == "test_pose")


@pytest.mark.parametrize("held_out", ["walk", "mocap/Walk.bvh", "WALK.BVH"])
def test_a_held_out_clip_that_names_a_training_one_fails_at_composition(held_out):
    with pytest.raises(ConfigError, match=r"subject.motion.test_pose: \['walk'\] also in subject.motion.train"):
        compose([f"subject.motion.test_pose=[dance_b,'{held_out}']"])


def test_augmentation_plans_retimed_and_mirrored_copies():
    cfg = compose(["subject.motion.train=[walk,run]", "synth.augment_speeds=[0.8,1.25]", "synth.augment_mirror=true"])
    names = [p.name for p in plan_clips(cfg.subject, cfg.synth) if p.split == "train"]
    assert names == ["train_walk", "train_run", "train_walk_x0.8", "train_walk_x1.25", "train_run_x0.8",
                     "train_run_x1.25", "train_walk_mirror", "train_run_mirror"]
    with pytest.raises(ConfigError, match="synth.augment_speeds"):
        compose(["synth.augment_speeds=[1.0]"])
