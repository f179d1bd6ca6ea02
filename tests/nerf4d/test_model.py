"""The 4D NeRF's rendering and its checkpoint: the termination depths against a closed form, and a checkpoint of
an older commit loaded when it used none of the options retired after commit 0429a94."""

import math

import numpy as np
import pytest
import torch

from smaga.errors import SmagaError
from smaga.nerf4d import CHECKPOINT, Grid, load_checkpoint
from smaga.nerf4d.model import FieldSpec, NeRF4D, render_rays, save_checkpoint


class _IdentityWarp:
    def canonicalise(self, x: torch.Tensor, views: torch.Tensor) -> torch.Tensor:
        return x


@pytest.mark.parametrize("q", [0.1, 0.25, 0.5])
def test_front_depth_is_the_alpha_quantile_of_a_slab(q):
    # a homogeneous slab of density SIGMA from depth A on: the accumulated opacity at depth s is
    # 1 - exp(-SIGMA (s - A)), so q of the ray's alpha lies in front of A - ln(1 - q alpha) / SIGMA
    SIGMA, A, near, far, S = 5.0, 1.0, 0.5, 1.5, 2000
    model = NeRF4D(FieldSpec([4, 8], 2, 4, 8, 4), np.array([-1.0, -1, 0]), np.array([1.0, 1, 2]), 2)
    model.canonical = lambda x, v: ((x[:, 2] > A).float() * SIGMA, torch.zeros(len(x), 3))
    grid = Grid(lo=np.array([-1.0, -1.0, 0.0]), voxel=0.1, shape=(20, 20, 20))
    one = torch.ones(1, 1)
    out = render_rays(model, _IdentityWarp(), grid, torch.ones(grid.shape, dtype=torch.bool),  # type: ignore[arg-type]
                      torch.zeros(1, 1, 3), torch.tensor([[[0.0, 0.0, 1.0]]]), near * one, far * one,
                      torch.zeros(1, dtype=torch.long), S, with_colour=False, with_surface=True, front_quantile=q)
    alpha = 1 - math.exp(-SIGMA * (far - A))
    torch.testing.assert_close(out["alpha"], torch.tensor([[alpha]]), atol=1e-3, rtol=0)
    step = (far - near) / S
    expect = A - math.log(1 - q * alpha) / SIGMA
    assert abs(float(out["front_depth"]) - expect) < 2 * step
    median = A - math.log(1 - 0.5 * alpha) / SIGMA
    assert abs(float(out["depth"]) - median) < 2 * step


def _saved(path, spec_extra: dict) -> NeRF4D:
    """A checkpoint whose spec carries extra (former) keys, as `save_checkpoint` wrote them up to 0429a94."""
    torch.manual_seed(0)
    model = NeRF4D(FieldSpec([4, 8], 2, 4, 4, 4), np.array([-1.0, -1, 0]), np.array([1.0, 1, 2]), 5)
    grid = Grid(lo=np.zeros(3), voxel=0.1, shape=(2, 2, 2))
    save_checkpoint(path, model, grid, torch.ones(2, 2, 2, dtype=torch.bool), {"frames": [0]})
    doc = torch.load(path, weights_only=True)
    doc["spec"] |= spec_extra
    torch.save(doc, path)
    return model


def test_a_checkpoint_round_trips(tmp_path):
    model = _saved(tmp_path / CHECKPOINT, {})
    loaded, grid, occ, meta = load_checkpoint(tmp_path / CHECKPOINT)
    assert loaded.spec == model.spec and grid.shape == (2, 2, 2) and bool(occ.all()) and meta == {"frames": [0]}
    for (name, a), b in zip(model.state_dict().items(), loaded.state_dict().values()):
        assert torch.equal(a, b), name


def test_an_older_checkpoint_loads_unless_it_used_a_retired_option(tmp_path):
    path = tmp_path / CHECKPOINT
    _saved(path, {"geometry": "density", "residual": "free", "motion_taus": []})
    assert load_checkpoint(path)[0].spec == FieldSpec([4, 8], 2, 4, 4, 4)
    for key, value in (("geometry", "sdf"), ("residual", "across_view"), ("motion_taus", [3.0])):
        _saved(path, {key: value})
        with pytest.raises(SmagaError, match=f"trained with {key}=.*retired after commit 0429a94"):
            load_checkpoint(path)
