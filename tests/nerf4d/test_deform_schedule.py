"""The residual's own learning rate (`nerf4d.deform_lr`) and its wait while the field forms (`deform_start`)."""

import numpy as np
import pytest
import torch

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.io.subject import PreparedSubject
from smaga.nerf4d.model import FieldSpec, NeRF4D
from smaga.nerf4d.stage import setup
from smaga.nerf4d.train import param_groups, train
from tests.nerf4d.ball import make_spinning_ball


def test_the_residual_gets_a_group_of_its_own_at_its_share_of_lr():
    free = NeRF4D(FieldSpec([8], 4, 16, 4, 4), np.zeros(3), np.ones(3), 6)
    groups = param_groups(free, 0.02, 0.1)
    assert [g["base_lr"] for g in groups] == [0.02, pytest.approx(0.002)]
    assert groups[1]["params"] == [free.deform.volume]
    ids = [id(p) for g in groups for p in g["params"]]
    assert sorted(ids) == sorted(id(p) for p in free.parameters()) and len(set(ids)) == len(ids)
    assert [g["base_lr"] for g in param_groups(free, 0.02, 1.0, separate=True)] == [0.02, 0.02]
    assert len(param_groups(free, 0.02, 1.0)) == 1  # the default path: one group, as before


def _trained(root, overrides: list[str]) -> NeRF4D:
    cfg = compose([f"paths.root={root}", "subject.name=ball", "profile=tiny", *overrides])
    s = setup(cfg, PreparedSubject(cfg.paths.prepared("ball")))
    train(s.model, s.warp, s.views, s.grid, s.occ, s.near, s.far, cfg.nerf4d, cfg.seed)
    return s.model


def test_deform_lr_scales_the_residuals_first_step_and_deform_start_holds_it(tmp_path):
    """Adam's first step is lr * sign(gradient) per entry, so at deform_lr 0.1 the residual's first step is a tenth
    of the default's, entry by entry; while training is before deform_start the residual stays at zero and the
    field takes the very steps it takes when the residual may move (a zero residual's own step is not yet seen)."""
    make_spinning_ball(tmp_path)
    one = ["nerf4d.iterations=1", "nerf4d.w_deform=0.1"]
    base = _trained(tmp_path, one)
    tenth = _trained(tmp_path, [*one, "nerf4d.deform_lr=0.1"])
    held = _trained(tmp_path, [*one, "nerf4d.deform_start=0.5"])
    moved = base.deform.volume.detach()
    assert moved.abs().max() > 0
    torch.testing.assert_close(tenth.deform.volume.detach(), 0.1 * moved, rtol=1e-5, atol=1e-9)
    assert held.deform.volume.abs().max() == 0
    for (name, p), q in zip(base.field.named_parameters(), held.field.parameters()):
        torch.testing.assert_close(q, p, rtol=0, atol=0, msg=name)


@pytest.mark.parametrize("override, message", [
    ("nerf4d.deform_lr=-1", r"nerf4d.deform_lr=-1.0, deform_start=0.0: expected a share of lr >= 0"),
    ("nerf4d.deform_start=1", r"nerf4d.deform_lr=1.0, deform_start=1.0: .* a share of training in \[0, 1\)"),
])
def test_bad_schedules_are_one_line_errors(tmp_path, override, message):
    make_spinning_ball(tmp_path)
    with pytest.raises(SmagaError, match=message):
        _trained(tmp_path, ["nerf4d.iterations=1", override])


def test_carry_forward_copies_the_last_admitted_slice_into_the_new_ones():
    torch.manual_seed(0)
    vol = NeRF4D(FieldSpec([8], 4, 16, 8, 4), np.zeros(3), np.ones(3), 8).deform
    with torch.no_grad():
        vol.volume.normal_()
    before = vol.slices().detach().clone()  # [3, R, R, T, R]
    vol.carry_forward(2, 4)
    after = vol.slices().detach()
    for k in (3, 4):
        assert torch.equal(after[:, :, :, k], before[:, :, :, 2])
    for k in (0, 1, 2, 5, 6, 7):
        assert torch.equal(after[:, :, :, k], before[:, :, :, k])


@pytest.mark.parametrize("t", [-1.0, -0.6, 0.0, 1 / 7 * 2 - 1, 0.33, 1.0])
def test_last_slice_is_the_upper_neighbour_a_time_reads(t):
    """A time reads slice last_slice(t) and, unless it sits on that slice, the one below; no later slice moves it:
    the slices the window has reached are exactly those its views read."""
    torch.manual_seed(1)
    vol = NeRF4D(FieldSpec([8], 4, 16, 8, 4), np.zeros(3), np.ones(3), 8).deform
    x, tt = torch.rand(16, 3) * 2 - 1, torch.full((16,), t)
    last = vol.last_slice(t)
    R = vol.res
    base = vol(x, tt)
    for k in range(1, vol.time_res):
        with torch.no_grad():
            vol.volume[..., k * R : (k + 1) * R] += 1.0
        moved = not torch.allclose(vol(x, tt), base)
        with torch.no_grad():
            vol.volume[..., k * R : (k + 1) * R] -= 1.0
        on_slice = abs((t + 1) * 0.5 * (vol.time_res - 1) - last) < 1e-6
        assert moved == (k == last or (k == last - 1 and not on_slice)), k  # slice 0 is held at zero


def test_progressive_carry_needs_a_window_and_time_slices(tmp_path):
    make_spinning_ball(tmp_path)
    with pytest.raises(SmagaError, match="nerf4d.progressive_carry with progressive_until=0.0, residual=free: needs"):
        _trained(tmp_path, ["nerf4d.iterations=1", "nerf4d.progressive_carry=true"])
    with pytest.raises(SmagaError, match="progressive_until=0.5, residual=motion: needs a progressive window and"):
        _trained(tmp_path, ["nerf4d.iterations=1", "nerf4d.progressive_carry=true", "nerf4d.progressive_until=0.5",
                            "nerf4d.residual=motion"])


def test_the_window_carries_the_residual_into_each_slice_it_admits(tmp_path):
    """Trained with the carry, every slice beyond the first window starts where the window's last slice was, so
    none is left at zero; without it the slices the window admits late start from zero."""
    make_spinning_ball(tmp_path)
    window = ["nerf4d.iterations=6", "nerf4d.progressive_until=0.5", "nerf4d.progressive_window=0.2",
              "nerf4d.w_deform=0.1"]
    carried = _trained(tmp_path, [*window, "nerf4d.progressive_carry=true"]).deform.slices().detach()
    assert all(carried[:, :, :, k].abs().max() > 0 for k in range(1, carried.shape[3]))
    plain = _trained(tmp_path, window).deform.slices().detach()
    assert not torch.equal(plain, carried)
