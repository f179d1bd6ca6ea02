import numpy as np
import torch

from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.model import FieldSpec, NeRF4D
from smaga.nerf4d.train import binary, deform_weights, losses
from smaga.nerf4d.warp import SkeletonWarp


def test_binary_is_four_a_one_minus_a_with_its_closed_form_gradient():
    a = torch.tensor([0.0, 1.0, 0.5, 0.25, 0.9], requires_grad=True)
    value = binary(a)
    torch.testing.assert_close(value, torch.tensor((0 + 0 + 1 + 0.75 + 0.36) / 5))
    value.backward()
    # d/da of mean 4 a (1 - a) = 4 (1 - 2a) / n: fog below 1/2 is pushed to empty, above to solid
    torch.testing.assert_close(a.grad, 4 * (1 - 2 * a.detach()) / 5)


def test_binary_of_no_samples_is_zero():
    assert float(binary(torch.zeros(0))) == 0.0


def _batch():
    g = torch.Generator().manual_seed(0)
    V, R, m = 2, 5, 7
    out = {"rgb": torch.rand(V, R, 3, generator=g), "alpha": torch.rand(V, R, generator=g),
           "distortion": torch.rand(V, R, generator=g), "opacity": torch.rand(m, generator=g),
           "occluded": torch.rand(m, generator=g), "offset": torch.rand(m, 3, generator=g) * 0.01}
    return out, torch.rand(V, R, 3, generator=g), torch.rand(V, R, generator=g)


def test_late_terms_switch_on_at_their_start_fraction():
    model = NeRF4D(FieldSpec([4], 2, 8, 2, 2), np.zeros(3), np.ones(3), 3)
    cfg = NeRF4DConfig(w_distortion=0.1, distortion_start=0.5, w_binary=0.2, binary_start=0.3)
    out, rgb, mask = _batch()
    early, mid, late = (losses(model, out, rgb, mask, cfg, f) for f in (0.1, 0.4, 0.6))
    a = out["opacity"]
    expect_bin = 0.2 * float((4 * a * (1 - a)).mean())
    assert float(early["binary"]) == 0.0 and float(early["distortion"]) == 0.0
    assert abs(float(mid["binary"]) - expect_bin) < 1e-6 and float(mid["distortion"]) == 0.0
    assert abs(float(late["distortion"]) - 0.1 * float(out["distortion"].mean())) < 1e-6
    # the switched-on terms are part of the total, the rest is unchanged
    assert abs(float((late["total"] - early["total"]).detach()) - float((late["binary"] + late["distortion"]).detach())) < 1e-5


class _TwoJointWarp(SkeletonWarp):
    """Just what deform_weights reads: one bone from (0, 0, 0) to (0, 0, 1)."""

    def __init__(self) -> None:  # noqa: D107 (no poses needed)
        self.joints_c = torch.tensor([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        self.parents = np.array([-1, 0])


def test_deform_weights_release_the_residual_away_from_the_bones():
    warp = _TwoJointWarp()
    assert deform_weights(torch.zeros(3, 3), warp, NeRF4DConfig()) is None  # default: uniform w_deform
    cfg = NeRF4DConfig(w_deform=10.0, w_deform_far=0.1, deform_body_radius=0.1, deform_release=0.1)
    d = torch.tensor([0.05, 0.1, 0.125, 0.15, 0.2, 0.5])  # distance from the bone's axis, mid-bone
    x = torch.stack([d, torch.zeros_like(d), torch.full_like(d, 0.5)], 1)
    u = ((d - 0.1) / 0.1).clamp(0, 1)
    expected = 10.0 + (0.1 - 10.0) * (3 * u**2 - 2 * u**3)  # closed-form smoothstep
    torch.testing.assert_close(deform_weights(x, warp, cfg), expected)
    out, rgb, mask = _batch()
    model = NeRF4D(FieldSpec([4], 2, 8, 2, 2), np.zeros(3), np.ones(3), 3)
    w = torch.linspace(0.0, 2.0, len(out["offset"]))
    term = losses(model, out, rgb, mask, cfg, 1.0, w)["deform"]
    torch.testing.assert_close(term, (w * out["offset"].pow(2).sum(-1)).mean())
    uniform = losses(model, out, rgb, mask, cfg, 1.0)["deform"]
    torch.testing.assert_close(uniform, 10.0 * out["offset"].pow(2).sum(-1).mean())
