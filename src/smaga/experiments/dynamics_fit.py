"""The learners of `smaga experiment dynamics`: skinning, the per-node pendulum prior, the SMAD deformer,
each fitted to the true node motion of the training sequences (no rendering)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from smaga.smad import Driving, Smad, State, node_positions, second_difference

SKINNING_STEPS = 200  # Adam steps of the skinning fit (the loss flattens well before; measured on skirt_long)
SKINNING_STRIDE = 3  # every third training frame: neighbouring frames repeat the same poses
MAX_PRIOR_HZ = 4.0  # the prior's natural frequency is clamped below this: semi-implicit Euler stays stable


@dataclass
class Motion:
    """One sequence with its nodes' true motion; x_drv, target and a_drv are filled by `residual_targets`."""

    split: str
    name: str
    drv: Driving
    true: Tensor  # [T, M, 3] world positions of the nodes under the ground-truth motion
    scored: Tensor  # [T] bool: frames the metrics count (not the settle and blend frames)
    target: Tensor | None = None  # [T, M, 3] r* = R_0^T (x_true - x_drv): the residual a deformer must produce
    a_drv: Tensor | None = None  # [T, M, 3] driving acceleration of the nodes in root axes (the inertial input)


def fit_skinning(sim: Smad, train: list[Motion]) -> float:
    """Least-squares skinning weights of the nodes on their true positions (softmax logits, Adam), then frozen.

    Returns the RMS distance (mm) of the driving positions from the true ones over the fitted frames."""
    frames = [torch.arange(0, m.drv.n_frames, SKINNING_STRIDE) for m in train]
    x = sim.x_nodes().detach()
    rmse = float("nan")
    if sim.skin_logits is not None:
        opt = torch.optim.Adam([sim.skin_logits], lr=0.05)
        for _ in range(SKINNING_STEPS):
            W = sim.skinning_weights()
            loss = sum(((node_positions(x, W, m.drv, f) - m.true[f]) ** 2).sum(-1).mean() for m, f in zip(train, frames))
            loss = loss / len(train)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            rmse = 1000.0 * math.sqrt(float(loss.detach()))
        sim.skin_logits.requires_grad_(False)
    return rmse


@torch.no_grad()
def residual_targets(sim: Smad, motions: list[Motion]) -> None:
    """Each motion's driving positions under the (fitted) weights, the true residual and the driving
    acceleration, both in root axes (what `Smad.evaluate` computes, with the same clamped second difference)."""
    W, x = sim.skinning_weights(), sim.x_nodes()
    for m in motions:
        x_drv = node_positions(x, W, m.drv, torch.arange(m.drv.n_frames))
        R = m.drv.root_rot  # [T, 3, 3]; v @ R is R^T v: world -> root axes
        m.target = (m.true - x_drv) @ R
        m.a_drv = second_difference(x_drv, m.drv.dt) @ R


class PendulumPrior(nn.Module):
    """r'' = -g_i a_drv_i - k_i r - gamma_i r' per node: a damped mass on a spring to its driving position that
    feels the share g_i of the carried frame's inertia (A1's prior without the edge springs)."""

    def __init__(self, M: int, hz: float, zeta: float) -> None:
        super().__init__()
        omega = 2 * math.pi * hz
        self.log_k = nn.Parameter(torch.full((M,), math.log(omega**2)))
        self.log_gamma = nn.Parameter(torch.full((M,), math.log(2 * zeta * omega)))
        self.gain = nn.Parameter(torch.ones(M))

    def stiffness(self) -> Tensor:
        return self.log_k.exp().clamp(max=(2 * math.pi * MAX_PRIOR_HZ) ** 2)

    def rollout(self, a_drv: Tensor, dt: float) -> Tensor:
        """Residuals [T, M, 3] from rest (r = 0, r' = 0 at frame 0) under a_drv [T, M, 3]; semi-implicit Euler."""
        k, gamma, g = self.stiffness()[:, None], self.log_gamma.exp()[:, None], self.gain[:, None]
        r = u = torch.zeros_like(a_drv[0])
        out = [r]
        for t in range(a_drv.shape[0] - 1):
            u = u + dt * (-g * a_drv[t] - k * r - gamma * u)
            r = r + dt * u
            out.append(r)
        return torch.stack(out)

    def summary(self) -> dict[str, float]:
        k, gamma = self.stiffness().detach(), self.log_gamma.exp().detach()
        return {"median_hz": float(k.sqrt().median()) / (2 * math.pi),
                "median_zeta": float((gamma / (2 * k.sqrt())).median()), "median_gain": float(self.gain.detach().median())}


def fit_prior(train: list[Motion], hz: float, zeta: float, iterations: int) -> tuple[PendulumPrior, dict[str, float]]:
    """The pendulum prior fitted through whole-sequence rollouts of every training motion (Adam)."""
    prior = PendulumPrior(train[0].true.shape[1], hz, zeta)
    opt = torch.optim.Adam(prior.parameters(), lr=0.05)
    loss = torch.zeros(())
    for _ in range(iterations):
        loss = sum(((prior.rollout(m.a_drv, m.drv.dt) - m.target) ** 2).sum(-1).mean() for m in train) / len(train)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    return prior, {"fit_rmse_mm": 1000.0 * math.sqrt(float(loss.detach()))} | prior.summary()


def true_state(sim: Smad, m: Motion, t: int) -> State:
    """The ground-truth rollout state at frame t: residual, its finite-difference velocity and history."""
    r, dt = m.target, m.drv.dt
    vel = [(r[t - j] - r[t - j - 1]) / dt if t - j >= 1 else torch.zeros_like(r[0]) for j in range(sim.cfg.tau_v)]
    hist = torch.stack(vel, 1) if vel else r.new_zeros(r.shape[1], 0, 3)
    u = (r[t] - r[t - 1]) / dt if t >= 1 else torch.zeros_like(r[0])
    return State(r=r[t], u=u, hist=hist, frame=t)


def fit_gnn(sim: Smad, train: list[Motion], iterations: int, window: int, seed: int) -> dict[str, float]:
    """The deformer's networks and physics trained on the true residual: each step rolls `window` frames from
    the true state at a random frame (history noise as train-smad adds), loss the mean squared residual error
    in units of max_residual / 3; Adam at train-smad's rates and decay, gradient clipping."""
    t_cfg = sim.cfg.train
    groups = [{"params": sim.network_parameters(), "lr": t_cfg.lr}]
    if sim.physics_parameters():
        groups.append({"params": sim.physics_parameters(), "lr": t_cfg.lr_physics})
    opt = torch.optim.Adam(groups)
    sched = torch.optim.lr_scheduler.ExponentialLR(opt, t_cfg.lr_decay ** (1.0 / max(iterations, 1)))
    gen = torch.Generator().manual_seed(seed)
    usable = [m for m in train if m.drv.n_frames > window]
    if not usable:
        return {"fit_loss": float("nan")}
    lengths = torch.tensor([float(m.drv.n_frames - window) for m in usable])
    scale = sim.cfg.max_residual / 3
    noise_std = t_cfg.noise_std * sim.stats.vel_std
    losses, t0 = [], time.perf_counter()
    for _ in range(iterations):
        m = usable[int(torch.multinomial(lengths, 1, generator=gen))]
        state = true_state(sim, m, int(torch.randint(0, m.drv.n_frames - window, (1,), generator=gen)))
        loss = torch.zeros(())
        for _ in range(window):
            noise = noise_std * torch.randn(state.hist.shape, generator=gen) if noise_std > 0 else None
            state = sim.integrate(state, sim.evaluate(m.drv, state, noise).accel, m.drv.dt)
            loss = loss + (((state.r - m.target[state.frame]) / scale) ** 2).sum(-1).mean()
        loss = loss / window
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_([p for g in groups for p in g["params"]], t_cfg.grad_clip)
        opt.step()
        sched.step()
        losses.append(float(loss.detach()))
    out = {"fit_loss": float(torch.tensor(losses[-max(1, iterations // 10):]).mean()),
           "seconds_per_iteration": (time.perf_counter() - t0) / iterations}
    gate = sim.mobility()
    if gate is not None:
        out["median_mobility"] = float(gate.detach().median())
    return out


@torch.no_grad()
def rollout_gnn(sim: Smad, m: Motion) -> Tensor:
    """The deformer's residuals [T, M, 3] over a whole sequence from its rest state (no decoding, no rendering)."""
    state = sim.initial_state(0)
    out = [state.r]
    for _ in range(m.drv.n_frames - 1):
        state = sim.integrate(state, sim.evaluate(m.drv, state).accel, m.drv.dt)
        out.append(state.r)
    return torch.stack(out)
