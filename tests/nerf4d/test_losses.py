import numpy as np
import torch

from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.model import FieldSpec, NeRF4D
from smaga.nerf4d.objective import binary, losses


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
           "opacity": torch.rand(m, generator=g), "occluded": torch.rand(m, generator=g),
           "offset": torch.rand(m, 3, generator=g) * 0.01}
    return out, torch.rand(V, R, 3, generator=g), torch.rand(V, R, generator=g)


def test_the_binary_term_switches_on_at_its_start_fraction():
    model = NeRF4D(FieldSpec([4], 2, 8, 2, 2), np.zeros(3), np.ones(3), 3)
    cfg = NeRF4DConfig(w_binary=0.2, binary_start=0.3)
    out, rgb, mask = _batch()
    early, late = (losses(model, out, rgb, mask, cfg, f) for f in (0.1, 0.4))
    a = out["opacity"]
    assert float(early["binary"]) == 0.0
    assert abs(float(late["binary"]) - 0.2 * float((4 * a * (1 - a)).mean())) < 1e-6
    # the switched-on term is part of the total, the rest is unchanged
    assert abs(float((late["total"] - early["total"]).detach()) - float(late["binary"].detach())) < 1e-6


def test_terms_against_closed_forms_and_the_total_is_their_sum():
    model = NeRF4D(FieldSpec([4], 2, 8, 2, 2), np.zeros(3), np.ones(3), 3)
    cfg = NeRF4DConfig(w_rgb=2.0, w_alpha=3.0, w_sparsity=0.5, w_occlusion=0.25, w_deform=10.0)
    out, rgb, mask = _batch()
    t = losses(model, out, rgb, mask, cfg)
    torch.testing.assert_close(t["rgb"], 2.0 * (out["rgb"] - rgb).pow(2).mean())
    torch.testing.assert_close(t["alpha"], 3.0 * (out["alpha"] - mask).pow(2).mean())
    torch.testing.assert_close(t["sparsity"], 0.5 * out["opacity"].mean())
    torch.testing.assert_close(t["occlusion"], 0.25 * (out["opacity"] * out["occluded"]).mean())
    torch.testing.assert_close(t["deform"], 10.0 * out["offset"].pow(2).sum(-1).mean())
    torch.testing.assert_close(t["total"], sum(v for k, v in t.items() if k != "total"))
