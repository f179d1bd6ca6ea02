"""The SDF geometry of the canonical field: VolSDF's Laplace density, numerical eikonal gradients, the beta schedule."""

import numpy as np
import pytest
import torch
from scipy.stats import laplace

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.field import CanonicalField, laplace_density
from smaga.nerf4d.model import FieldSpec, NeRF4D, load_checkpoint, save_checkpoint
from smaga.nerf4d.hull import Grid
from smaga.nerf4d.stage import field_spec
from smaga.nerf4d.train import eikonal, sdf_beta


def test_laplace_density_is_the_laplace_cdf_of_minus_the_sdf_over_beta():
    s = np.linspace(-0.2, 0.2, 81)
    for beta in (0.005, 0.02, 0.1):
        got = laplace_density(torch.as_tensor(s, dtype=torch.float64), beta).numpy()
        np.testing.assert_allclose(got, laplace.cdf(-s, scale=beta) / beta, rtol=1e-10)
    # inside 1 / beta, on the surface 1 / (2 beta)
    assert float(laplace_density(torch.tensor(0.0), 0.01)) == pytest.approx(50.0)
    assert float(laplace_density(torch.tensor(-1.0), 0.01)) == pytest.approx(100.0)


def test_laplace_density_gradient_matches_finite_differences():
    s = torch.tensor([-0.03, -0.004, 0.002, 0.05], dtype=torch.float64, requires_grad=True)
    torch.autograd.gradcheck(lambda x: laplace_density(x, 0.01), (s,))


def _sdf_model(seed=0):
    torch.manual_seed(seed)
    spec = FieldSpec([8, 16], 4, 16, 4, 4, geometry="sdf")
    return NeRF4D(spec, np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0]), n_times=5)


def test_numerical_sdf_gradient_matches_autograd():
    model = _sdf_model().double()
    # in float64 with a step far below a plane cell, central differences are exact except across a kink of
    # the bilinear planes or the ReLU, which a 1e-7 step almost never straddles
    x = (torch.rand(64, 3, dtype=torch.float64) * 1.2 - 0.6 + torch.tensor([0.0, 0.0, 1.0])).requires_grad_()
    views = torch.randint(0, 5, (64,))
    sdf = model.field.sdf(model.normalise(x), model.time_coord(views).double())
    (auto,) = torch.autograd.grad(sdf.sum(), x)
    num = model.sdf_gradient(x.detach(), views, eps=1e-7)
    torch.testing.assert_close(num, auto, atol=1e-6, rtol=1e-5)


def test_eikonal_is_zero_for_a_distance_and_positive_otherwise():
    model = _sdf_model()
    # make the decoder output an exact (scaled) distance along x: sdf = x_m (metres), |grad| = 1
    radius = float(model.radius)


    pts = torch.rand(200, 3)
    out = {"x_sk": pts, "offset": torch.zeros_like(pts), "view": torch.zeros(200, dtype=torch.long),
           "opacity": torch.zeros(200)}
    cfg = NeRF4DConfig(eikonal_points=64, eikonal_eps=0.01)
    model.field.sdf = lambda xn, t: xn[:, 0] * radius  # normalised x back to metres: a unit-slope SDF
    assert float(eikonal(model, out, cfg)) == pytest.approx(0.0, abs=1e-10)
    model.field.sdf = lambda xn, t: 3.0 * xn[:, 0] * radius  # slope 3: (3 - 1)^2
    assert float(eikonal(model, out, cfg)) == pytest.approx(4.0, rel=1e-5)


def test_eikonal_of_a_density_field_is_zero():
    torch.manual_seed(0)
    model = NeRF4D(FieldSpec([8], 4, 16, 4, 4), np.zeros(3), np.ones(3), n_times=3)
    out = {"x_sk": torch.rand(10, 3), "offset": torch.zeros(10, 3), "view": torch.zeros(10, dtype=torch.long),
           "opacity": torch.zeros(10)}
    assert float(eikonal(model, out, NeRF4DConfig())) == 0.0


def test_beta_anneals_geometrically_from_start_to_end():
    cfg = NeRF4DConfig(sdf_beta_start=0.04, sdf_beta_end=0.01)
    assert sdf_beta(cfg, 0.0) == pytest.approx(0.04)
    assert sdf_beta(cfg, 0.5) == pytest.approx(0.02)
    assert sdf_beta(cfg, 1.0) == pytest.approx(0.01)


def test_sdf_field_starts_transparent_and_is_bounded_by_one_over_beta():
    torch.manual_seed(0)
    f = CanonicalField([8, 16], time_res=4, features=4, hidden=16, geometry="sdf")
    sigma, _ = f(torch.rand(100, 3) * 2 - 1, torch.zeros(100))
    assert float(sigma.detach().max()) < 0.5 / float(f.beta)  # outside the surface everywhere at the start
    with torch.no_grad():
        f.mlp[2].bias[0] = -100.0
    sigma, _ = f(torch.rand(100, 3) * 2 - 1, torch.zeros(100))
    torch.testing.assert_close(sigma, torch.full((100,), 1 / float(f.beta)))


def test_checkpoint_round_trip_keeps_the_geometry_and_beta(tmp_path):
    model = _sdf_model()
    model.field.beta.fill_(0.0123)
    grid = Grid(lo=np.zeros(3), voxel=0.1, shape=(2, 2, 2))
    save_checkpoint(tmp_path / "c.pt", model, grid, torch.ones(2, 2, 2, dtype=torch.bool), {})
    back = load_checkpoint(tmp_path / "c.pt")[0]
    assert back.spec.geometry == "sdf" and float(back.field.beta) == pytest.approx(0.0123)
    x = torch.rand(20, 3)
    torch.testing.assert_close(back.canonical(x, torch.zeros(20, dtype=torch.long))[0],
                               model.canonical(x, torch.zeros(20, dtype=torch.long))[0])


def test_bad_geometry_settings_are_one_line_errors():
    with pytest.raises(SmagaError, match="nerf4d.geometry='mesh'"):
        field_spec(compose(["nerf4d.geometry=mesh"]))
    with pytest.raises(SmagaError, match="need 0 < end <= start"):
        field_spec(compose(["nerf4d.geometry=sdf", "nerf4d.sdf_beta_end=0.1"]))
