"""Training the LBS avatar: the photometric loss, one optimiser step, the loop, checkpoints and resume.

Loss (the same photometric term as SMAD): L1 between the render over a black background and the frame, on
the train split's camera(s), plus the skinning-field and offset regularisers. One random train view per
iteration; the frame order comes from a seeded torch.Generator saved in the checkpoint, so a resumed run
repeats the uninterrupted one exactly (on CPU, at a fixed thread count).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from tqdm import tqdm

from smaga.errors import SmagaError
from smaga.io.outputs import save_state, save_torch
from smaga.lbs import densify
from smaga.lbs.config import LbsConfig
from smaga.lbs.data import TrainViews
from smaga.lbs.model import GAUSSIAN_PARAMS, LbsAvatar
from smaga.render import RenderConfig, render


class FingerprintMismatch(SmagaError):
    """The checkpoint was trained under another config, seed or subject."""


@dataclass
class TrainState:
    """Everything besides the model and optimiser that a resumed run needs."""

    iteration: int
    gen: torch.Generator
    densify_state: dict[str, torch.Tensor]
    history: list[float] = field(default_factory=list)  # L1 per logging interval (mean)


def build_optimizer(model: LbsAvatar, cfg: LbsConfig) -> torch.optim.Adam:
    """Adam with one named group per per-Gaussian parameter, plus the field and offset networks."""
    t = cfg.train
    lrs = {"means": t.lr_means, "log_scales": t.lr_scales, "quats": t.lr_quats,
           "opacity_logits": t.lr_opacity, "color_logits": t.lr_colors}  # fmt: skip
    groups: list[dict[str, Any]] = [{"name": n, "params": [getattr(model, n)], "lr": lrs[n]} for n in GAUSSIAN_PARAMS]
    if model.field is not None:
        groups.append({"name": "skinning", "params": list(model.field.parameters()), "lr": t.lr_skinning})
    if model.non_rigid is not None:
        groups.append({"name": "non_rigid", "params": list(model.non_rigid.parameters()), "lr": cfg.non_rigid.lr})
    return torch.optim.Adam(groups, eps=1e-15)


def means_lr(cfg: LbsConfig, iteration: int) -> float:
    """3DGS's exponential (log-linear) decay of the position learning rate."""
    t = cfg.train
    frac = min(1.0, iteration / max(1, t.iterations - 1))
    return math.exp((1 - frac) * math.log(t.lr_means) + frac * math.log(t.lr_means_final))


def render_posed(model: LbsAvatar, data: TrainViews, view: int, step: int, rcfg: RenderConfig):
    """Pose the avatar at train view `view` and render it over black: (RenderOutput, Posed)."""
    cam_id, k = data.views[view]
    cam = data.cameras[cam_id]
    posed = model(data.driving.bones[k], data.driving.local_rot[k], step)
    # a batch of one camera: the single-camera form returns views of the outputs, whose .grad stays None
    out = render(posed.means, None, None, posed.opacities, posed.colors, cam.viewmat[None], cam.K[k][None],
                 cam.width, cam.height, config=rcfg, covars=posed.covariances)  # fmt: skip
    return out, posed


def train_step(model: LbsAvatar, opt: torch.optim.Adam, data: TrainViews, state: TrainState, cfg: LbsConfig,
               rcfg: RenderConfig) -> dict[str, float]:  # fmt: skip
    """One iteration on one random train view; returns the named loss terms."""
    view = int(torch.randint(len(data.views), (1,), generator=state.gen))
    for group in opt.param_groups:
        if group["name"] == "means":
            group["lr"] = means_lr(cfg, state.iteration)
    out, posed = render_posed(model, data, view, state.iteration, rcfg)
    out.means2d.retain_grad()
    l1 = (out.image[0] - data.images[view]).abs().mean()
    loss = l1 + cfg.skinning.reg_weight * posed.reg_skinning + cfg.non_rigid.reg_weight * posed.reg_offsets
    if not torch.isfinite(loss):
        raise SmagaError(f"train-lbs: loss became {loss.item()} at iteration {state.iteration}")
    opt.zero_grad(set_to_none=True)
    loss.backward()
    # one non-finite gradient (a degenerate Gaussian) would turn its parameters, then the image, to NaN
    for group in opt.param_groups:
        for p in group["params"]:
            if p.grad is not None:
                torch.nan_to_num_(p.grad, nan=0.0, posinf=0.0, neginf=0.0)
    if cfg.densify.enabled:
        cam = data.cameras[data.views[view][0]]
        densify.accumulate(state.densify_state, out.means2d.grad[0], out.radii[0], cam.width, cam.height)
    opt.step()
    return {"l1": l1.item(), "reg_skinning": posed.reg_skinning.item(), "reg_offsets": posed.reg_offsets.item()}


def _densify_now(cfg: LbsConfig, iteration: int) -> bool:
    d, n = cfg.densify, cfg.train.iterations
    return d.enabled and d.start * n <= iteration < d.stop * n and iteration > 0 and iteration % d.every == 0


def train(model: LbsAvatar, data: TrainViews, cfg: LbsConfig, work: Path, state: TrainState,
          opt: torch.optim.Adam, live: Any, rcfg: RenderConfig, fingerprint: str) -> TrainState:  # fmt: skip
    """Run iterations state.iteration .. cfg.train.iterations, logging and saving the resume state (checkpoint
    and log, smaga.io.outputs) into the folder `work` along the way."""
    t = cfg.train
    window: list[float] = []
    bar = tqdm(range(state.iteration, t.iterations), initial=state.iteration, total=t.iterations,
               desc="train-lbs", dynamic_ncols=True)  # fmt: skip
    for _ in bar:
        losses = train_step(model, opt, data, state, cfg, rcfg)
        window.append(losses["l1"])
        state.iteration += 1
        if _densify_now(cfg, state.iteration):
            stats = densify.densify_and_prune(model, opt, state.densify_state, cfg.densify,
                                              cfg.gaussians.max_gaussians, state.gen)  # fmt: skip
            live.log_metric("train/gaussians", stats["gaussians"])
        if state.iteration % t.log_every == 0 or state.iteration == t.iterations:
            state.history.append(sum(window) / len(window))
            for name, value in losses.items():
                live.log_metric(f"train/{name}", value)
            live.log_metric("train/l1_mean", state.history[-1])
            live.next_step()
            bar.set_postfix(l1=f"{state.history[-1]:.4f}", n=model.n_gaussians)
            window = []
        if state.iteration % t.checkpoint_every == 0 or state.iteration == t.iterations:
            save_state(work, lambda path: save_checkpoint(path, model, opt, state, fingerprint), Path(live.dir))
    return state


def save_checkpoint(path: Path, model: LbsAvatar, opt: torch.optim.Adam, state: TrainState, fingerprint: str) -> None:
    doc = {
        "fingerprint": fingerprint,
        "iteration": state.iteration,
        "model": model.state_dict(),
        "optimizer": opt.state_dict(),
        "gen": state.gen.get_state(),
        "densify_state": state.densify_state,
        "history": state.history,
    }
    save_torch(path, doc)  # the bytes repeat run to run, resumed or not, so `dvc repro` reproduces them


def load_checkpoint(path: Path, model: LbsAvatar, cfg: LbsConfig, fingerprint: str) -> tuple[TrainState, torch.optim.Adam]:
    """Restore model, optimiser and state; SmagaError when the file is unreadable or from another config."""
    try:  # weights_only: a crafted checkpoint cannot run code on resume
        doc = torch.load(path, map_location=model.means.device, weights_only=True)
    except Exception as err:  # noqa: BLE001 - torch raises many types for a corrupt or unsafe file
        first = (str(err).strip().splitlines() or [""])[0]
        raise SmagaError(f"{path}: unreadable checkpoint ({type(err).__name__}: {first}); delete it to train from "
                         "scratch") from None
    if doc.get("fingerprint") != fingerprint:
        raise FingerprintMismatch(f"{path}: checkpoint from another config, seed or subject")
    sd = doc["model"]
    device = model.means.device
    model.set_gaussian_params({n: sd[n].clone().to(device) for n in GAUSSIAN_PARAMS})
    model.load_state_dict(sd)
    opt = build_optimizer(model, cfg)
    opt.load_state_dict(doc["optimizer"])
    gen = torch.Generator()
    gen.set_state(doc["gen"].cpu())
    return TrainState(doc["iteration"], gen, doc["densify_state"], list(doc["history"])), opt
