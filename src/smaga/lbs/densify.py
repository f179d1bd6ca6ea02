"""3DGS adaptive density control for the LBS avatar: clone, split and prune canonical Gaussians.

The statistic is 3DGS's: the mean over visible iterations of |d loss / d means2d| in NDC units (pixel
gradient times half the image size). Gaussians above the threshold are cloned when small and split in two
(samples from the Gaussian, scales / 1.6) when large; low-opacity Gaussians are pruned. Adam's moments
follow their Gaussians (zeros for new ones), as in gsplat's strategy/ops.py. Opacity reset is left out: with
a few thousand iterations it costs more than it gains.
"""

from __future__ import annotations

import torch

from smaga.body.rotations import quat_to_matrix
from smaga.lbs.config import DensifyConfig
from smaga.lbs.model import GAUSSIAN_PARAMS, LbsAvatar


def initial_state(n: int, device: torch.device | str = "cpu") -> dict[str, torch.Tensor]:
    """Accumulators of the densification statistic for n Gaussians."""
    return {"grad_sum": torch.zeros(n, device=device), "count": torch.zeros(n, device=device)}


def accumulate(state: dict[str, torch.Tensor], means2d_grad: torch.Tensor, radii: torch.Tensor,
               width: int, height: int) -> None:  # fmt: skip
    """Add one iteration's view-space gradients [N, 2] of the Gaussians with radii [N, 2] > 0."""
    N = means2d_grad.shape[0]
    assert means2d_grad.shape == (N, 2) and radii.shape == (N, 2), (means2d_grad.shape, radii.shape)
    ndc = means2d_grad * means2d_grad.new_tensor([width / 2.0, height / 2.0])
    visible = (radii > 0).all(-1)
    state["grad_sum"] += torch.where(visible, ndc.norm(dim=-1), torch.zeros_like(ndc[:, 0]))
    state["count"] += visible.float()


def _edit_optimizer(optimizer: torch.optim.Optimizer, model: LbsAvatar, keep: torch.Tensor,
                    new: dict[str, torch.Tensor]) -> None:  # fmt: skip
    """Keep rows `keep` (bool [N]) of every per-Gaussian parameter, append `new` rows, carry Adam state."""
    params = {}
    for group in optimizer.param_groups:
        name = group["name"]
        if name not in GAUSSIAN_PARAMS:
            continue
        old = group["params"][0]
        value = torch.nn.Parameter(torch.cat([old.detach()[keep], new[name]], 0))
        st = optimizer.state.pop(old, None)
        if st is not None:
            for key in ("exp_avg", "exp_avg_sq"):
                pad = torch.zeros_like(new[name])
                st[key] = torch.cat([st[key][keep], pad], 0)
            optimizer.state[value] = st
        group["params"] = [value]
        params[name] = value
    model.set_gaussian_params(params)


def densify_and_prune(model: LbsAvatar, optimizer: torch.optim.Optimizer, state: dict[str, torch.Tensor],
                      cfg: DensifyConfig, max_gaussians: int, gen: torch.Generator) -> dict[str, int]:  # fmt: skip
    """One density-control step; resets `state` for the new count and returns what it did."""
    N = model.n_gaussians
    avg = state["grad_sum"] / state["count"].clamp_min(1.0)
    with torch.no_grad():
        scales = model.log_scales.exp()
        big = scales.max(-1).values > cfg.split_scale
        hot = avg > cfg.grad_threshold
        budget = max(0, max_gaussians - N)
        # a split adds one Gaussian (the parent becomes two children), a clone adds one: the hottest first
        candidates = torch.nonzero(hot).flatten()
        candidates = candidates[torch.argsort(avg[candidates], descending=True, stable=True)][:budget]
        split = torch.zeros(N, dtype=torch.bool, device=avg.device)
        clone = torch.zeros(N, dtype=torch.bool, device=avg.device)
        split[candidates[big[candidates]]] = True
        clone[candidates[~big[candidates]]] = True
        new = {name: getattr(model, name).detach()[clone] for name in GAUSSIAN_PARAMS}
        children = _split_children(model, split, gen)
        new = {name: torch.cat([new[name], children[name]], 0) for name in GAUSSIAN_PARAMS}
        opac = torch.sigmoid(model.opacity_logits)
        keep = ~split & (opac > cfg.prune_opacity)
        new_opac = torch.sigmoid(new["opacity_logits"])
        new = {name: v[new_opac > cfg.prune_opacity] for name, v in new.items()}
    _edit_optimizer(optimizer, model, keep, new)
    state.update(initial_state(model.n_gaussians, model.means.device))
    return {"cloned": int(clone.sum()), "split": int(split.sum()), "pruned": int((~keep & ~split).sum()),
            "gaussians": model.n_gaussians}  # fmt: skip


def _split_children(model: LbsAvatar, split: torch.Tensor, gen: torch.Generator) -> dict[str, torch.Tensor]:
    """Two children per selected Gaussian, centred at samples of the parent, scales divided by 1.6 (3DGS)."""
    idx = torch.nonzero(split).flatten().repeat(2)
    scales = model.log_scales.detach()[idx].exp()
    R = quat_to_matrix(model.quats.detach()[idx])
    noise = torch.randn(idx.shape[0], 3, generator=gen).to(scales.device) * scales
    return {
        "means": model.means.detach()[idx] + (R @ noise[:, :, None])[:, :, 0],
        "log_scales": (scales / 1.6).log(),
        "quats": model.quats.detach()[idx],
        "opacity_logits": model.opacity_logits.detach()[idx],
        "color_logits": model.color_logits.detach()[idx],
    }
