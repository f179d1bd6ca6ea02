"""L_SMAD = L_RGB + lambda_iso L_iso + lambda_damp L_damp (+ lambda_fd L_fd for A1), as a dict of named terms.

Scale conventions (ours; the paper gives sums without units): every term is a mean, so its weight does not
change with M, E or the window length; L_iso is measured in units of the median rest edge length and L_damp
and L_fd in units of the driving motion's velocity and acceleration std, so the paper's weights (0.1, 0.01)
act on O(1) quantities.
"""

from __future__ import annotations

import torch
from torch import Tensor

from smaga.smad.config import SmadConfig
from smaga.smad.rollout import Rollout
from smaga.smad.simulator import Smad


def rgb_l1(pred: Tensor, target: Tensor) -> Tensor:
    """Mean absolute error of images [..., H, W, 3]."""
    assert pred.shape == target.shape, f"pred {tuple(pred.shape)} != target {tuple(target.shape)}"
    return (pred - target).abs().mean()


def iso_loss(y: Tensor, senders: Tensor, receivers: Tensor, rest_lengths: Tensor, scale: float,
             saturation: float = 0.0) -> Tensor:
    """mean_(i,j) rho(s_ij) over edges, s_ij = (|x_i - x_j| - L_ij) / scale; y [M, 3], rest_lengths [E].

    rho(s) = s^2 (saturation 0, the paper's), or the Geman-McClure kernel c^2 s^2 / (s^2 + c^2) with
    c = saturation: s^2 for small strains, at most c^2. Why: the nodes ride on the skeleton, so an edge between
    two limbs (thigh to thigh) is strained by the articulation itself, many edge lengths; squared, the 1 % of
    such edges made 75-97 % of L_iso and the residual fought the skeleton (docs/smad.md).
    """
    assert y.ndim == 2 and y.shape[1] == 3, f"y {tuple(y.shape)} != [M, 3]"
    assert saturation >= 0, f"saturation {saturation} < 0"
    length = (y[senders] - y[receivers]).norm(dim=-1)
    s2 = ((length - rest_lengths) / scale) ** 2
    if saturation > 0:
        c2 = saturation**2
        s2 = c2 * s2 / (s2 + c2)
    return s2.mean()


def damp_loss(u: Tensor, vel_std: float) -> Tensor:
    """mean_i |v_i / vel_std|^2 of the residual velocities u [M, 3]."""
    return ((u / vel_std) ** 2).sum(-1).mean()


def fd_loss(accel: Tensor, target: Tensor, acc_std: float) -> Tensor:
    """mean_i |(a_i - a_msd_i) / acc_std|^2: the network's acceleration against the mass-spring-damper prior."""
    assert accel.shape == target.shape, f"accel {tuple(accel.shape)} != target {tuple(target.shape)}"
    return (((accel - target) / acc_std) ** 2).sum(-1).mean()


def regularisers(sim: Smad, ro: Rollout) -> dict[str, Tensor]:
    """L_iso and L_damp over the output frames' states, L_fd over the integrated steps (when A1 is on)."""
    cfg, s = sim.cfg, sim.stats
    out_steps = [(st, ev) for st, ev in ro.steps if st.frame in ro.frames]
    iso = torch.stack([iso_loss(ev.y, sim.senders, sim.receivers, sim.edge_rest_lengths(), s.edge_scale,
                                cfg.iso_saturation)
                       for _, ev in out_steps]).mean()
    damp = torch.stack([damp_loss(st.u, s.vel_std) for st, _ in out_steps]).mean()
    terms = {"iso": iso, "damp": damp}
    if cfg.physics_reg and ro.integrated:
        terms["fd"] = torch.stack([fd_loss(ev.accel, sim.fd_target(st, ev), s.acc_std)
                                   for st, ev in ro.steps[: ro.integrated]]).mean()
    return terms


def total_loss(cfg: SmadConfig, rgb: Tensor, reg: dict[str, Tensor]) -> dict[str, Tensor]:
    """All named terms plus `total`, weighted by the config."""
    total = rgb + cfg.lambda_iso * reg["iso"] + cfg.lambda_damp * reg["damp"]
    if "fd" in reg:
        total = total + cfg.lambda_fd * reg["fd"]
    if "traj" in reg:
        total = total + cfg.train.lambda_traj * reg["traj"]
    return {"rgb": rgb, **reg, "total": total}
