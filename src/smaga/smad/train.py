"""Training through rollouts: truncated BPTT over windows growing window_start -> window_end, round-robin over
the training clips, each clip carrying its own detached rollout state from window to window (HOOD / GNS)."""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import Tensor

from smaga.errors import SmagaError
from smaga.runtime import stop_unless_finite
from smaga.io.outputs import CHECKPOINT, STATE, restore_log, save_state, save_torch
from smaga.io.subject import PreparedSubject
from smaga.smad.config import SmadConfig
from smaga.smad.data import Clip, camera_tensors, clip_of, load_targets
from smaga.smad.features import random_walk_noise
from smaga.smad.losses import damp_loss, iso_loss, regularisers, rgb_l1, total_loss
from smaga.smad.render_nodes import render_frames
from smaga.smad.rollout import rollout
from smaga.smad.simulator import Smad, State
from smaga.smad.trajectories import FreeTrajectories, trajectory_loss

RECENT = 50  # iterations the summary's final losses average over


@dataclass
class TrainClip:
    clip: Clip
    targets: Tensor  # [T, C, H, W, 3] every frame of the clip from the training cameras
    viewmats: Tensor  # [C, 4, 4]
    Ks: Tensor  # [T, C, 3, 3] every frame's intrinsics
    width: int
    height: int


def train_clips(subject: PreparedSubject, device: str) -> list[TrainClip]:
    """Every sequence of the subject's train split with its target frames and training cameras."""
    split = subject.splits().get("train")
    if split is None or not split.sequences:
        raise SmagaError(f"{subject.root / 'splits.json'}: no train split")
    cams = subject.cameras()
    out = []
    for seq in split.sequences:
        clip = clip_of(subject, seq, device)
        if clip.outputs != list(range(clip.first, clip.first + clip.drv.n_frames)):
            raise SmagaError(f"{subject.root / 'splits.json'}: train sequence '{seq.name}' is not consecutive")
        vm, K, w, h = camera_tensors(cams, split.cameras, clip.outputs, device)
        out.append(TrainClip(clip, load_targets(subject, split.cameras, clip), vm, K, w, h))
    return out


def warmup_iterations(cfg: SmadConfig) -> int:
    """Iterations of the warm-up phase (deformer frozen, one frame each) before the rollout windows."""
    t = cfg.train
    return min(t.iterations, max(0, round(t.warmup * t.iterations)))


def window_length(cfg: SmadConfig, it: int) -> int:
    """Curriculum: linear growth from window_start to window_end over window_ramp of the dynamics iterations."""
    t = cfg.train
    w = warmup_iterations(cfg)
    ramp = max(1, round(t.window_ramp * (t.iterations - w)))
    frac = min(1.0, max(0, it - w) / ramp)
    return max(1, round(t.window_start + frac * (t.window_end - t.window_start)))


def _schedule(decay: float, start: int, end: int):
    """Exponential decay to `decay` between iterations start and end (constant before and after)."""
    rate = math.log(decay) / max(1, end - start)
    return lambda it: math.exp(rate * min(max(it - start, 0), end - start))


class Trainer:
    """Holds the optimisation state (model, optimiser, schedule, per-clip rollout cursors, noise generator)."""

    def __init__(self, cfg: SmadConfig, sim: Smad, clips: list[TrainClip], seed: int, render_cfg: Any,
                 fingerprint: str) -> None:
        if not clips:
            raise SmagaError("train-smad: no training clips")
        self.cfg, self.sim, self.clips, self.render_cfg, self.fingerprint = cfg, sim, clips, render_cfg, fingerprint
        t = cfg.train
        self.warmup = warmup_iterations(cfg)
        self.traj = (FreeTrajectories([c.clip.drv.n_frames for c in clips], sim.n_nodes, t.trajectory_knots)
                     .to(sim.x_rest.device) if t.trajectory_knots > 0 else None)
        gauss = sim.gaussian_parameters()
        lrs = {"colour": t.lr_colour, "opacity": t.lr_opacity, "scale": t.lr_scale, "rotation": t.lr_rotation,
               "position": t.lr_position}
        # what gets gradient in the dynamics phase only (networks, codes, mobility, prior) decays over that phase:
        # on the whole run's schedule it would start it at lr_decay^warmup (11 % at 95 % warm-up) and hardly move
        dynamic = [{"params": sim.network_parameters(), "lr": t.lr},
                   {"params": sim.code_parameters(), "lr": t.lr_appearance},
                   {"params": sim.physics_parameters(), "lr": t.lr_physics}]
        groups = [{"params": sim.skinning_parameters(), "lr": t.lr_appearance}]
        groups += [{"params": gauss[k], "lr": lrs[k]} for k in lrs if k in gauss]
        if self.traj is not None:  # learns in the warm-up only (the windows read it detached)
            groups.append({"params": list(self.traj.parameters()), "lr": t.lr_trajectory})
        groups = [g for g in dynamic + groups if g["params"]]
        n_dynamic = sum(1 for g in dynamic if g["params"])
        self.optim = torch.optim.Adam(groups)
        dyn = _schedule(t.lr_decay, self.warmup, t.iterations)
        rest = _schedule(t.lr_decay, 0, t.iterations)
        lambdas = [dyn] * n_dynamic + [rest] * (len(groups) - n_dynamic)
        self.sched = torch.optim.lr_scheduler.LambdaLR(self.optim, lambdas)
        self.gen = torch.Generator().manual_seed(seed + 1)
        self.cursors: list[State] = [sim.initial_state(0) for _ in clips]
        self.iteration = 0
        self.recent: list[dict[str, float]] = []  # the last RECENT iterations' losses, for the summary

    def _noise(self) -> Tensor:
        std = self.cfg.train.noise_std * self.sim.stats.vel_std
        shape = (self.sim.n_nodes, self.cfg.tau_v, 3)
        return random_walk_noise(shape, std, self.gen).to(self.sim.x_rest.device)

    def _warmup_losses(self) -> tuple[dict[str, Tensor], float]:
        """One random training frame with the deformer frozen (no U_psi deltas): appearance + skinning, and the
        free trajectory when there is one (r from its knots, with L_iso and L_damp on it), else r = 0."""
        k = int(torch.randint(len(self.clips), (1,), generator=self.gen))
        tc = self.clips[k]
        t = int(torch.randint(tc.clip.drv.n_frames, (1,), generator=self.gen))
        state = self.sim.initial_state(t)
        if self.traj is not None:
            state.r = self.traj.residual(k, t)
        g = self.sim.gaussians(tc.clip.drv, state, None)
        images = render_frames([g], tc.viewmats, tc.Ks[[t]], tc.width, tc.height, self.render_cfg)
        rgb = rgb_l1(images, tc.targets[[t]].to(images.device))
        if self.traj is None:
            return {"rgb": rgb, "total": rgb}, 1.0
        cfg, s = self.sim.cfg, self.sim.stats
        iso = iso_loss(g.means, self.sim.senders, self.sim.receivers, self.sim.edge_rest_lengths(), s.edge_scale,
                       cfg.iso_saturation)  # on world positions: lengths do not depend on the frame's axes
        damp = damp_loss(self.traj.velocity(k).reshape(-1, 3) / tc.clip.drv.dt, s.vel_std)
        total = rgb + cfg.lambda_iso * iso + cfg.lambda_damp * damp
        return {"rgb": rgb, "iso": iso, "damp": damp, "total": total}, 1.0

    def _window_losses(self) -> tuple[dict[str, Tensor], float]:
        """One window of the next clip (round-robin), continuing its detached rollout state."""
        k = (self.iteration - self.warmup) % len(self.clips)
        tc, state = self.clips[k], self.cursors[k]
        T = tc.clip.drv.n_frames
        if state.frame >= T - 1:  # the clip is used up: start again from its rest state
            state = self.sim.initial_state(0)
        n = min(window_length(self.cfg, self.iteration), T - 1 - state.frame)
        ro = rollout(self.sim, tc.clip.drv, state, n, include_start=False, noise=self._noise)
        images = render_frames(ro.gaussians, tc.viewmats, tc.Ks[ro.frames], tc.width, tc.height, self.render_cfg)
        rgb = rgb_l1(images, tc.targets[ro.frames].to(images.device))
        self.cursors[k] = ro.state.detach()
        reg = regularisers(self.sim, ro)
        if self.traj is not None:  # the windows learn to reproduce the warm-up's free trajectory
            scale = self.cfg.max_residual / 3
            reg["traj"] = torch.stack([trajectory_loss(st.r, self.traj.residual(k, st.frame).detach(), scale)
                                       for st, _ in ro.steps if st.frame in ro.frames]).mean()
        return total_loss(self.cfg, rgb, reg), float(n)

    def step(self) -> dict[str, float]:
        """One iteration: a warm-up frame, or a rollout window (render, backpropagate, clip, step). Returns the
        loss terms."""
        warm = self.iteration < self.warmup
        losses, n = self._warmup_losses() if warm else self._window_losses()
        self.optim.zero_grad(set_to_none=True)
        losses["total"].backward()
        params = list(self.sim.parameters()) + ([] if self.traj is None else list(self.traj.parameters()))
        gnorm = torch.nn.utils.clip_grad_norm_(params, self.cfg.train.grad_clip)
        # clip_grad_norm_ scales a NaN gradient to NaN: a non-finite step would poison every parameter
        stop_unless_finite(f"train-smad ({self.cfg.method})", self.iteration, loss=losses["total"].detach(),
                           grad_norm=gnorm)
        self.optim.step()
        self.sched.step()
        self.iteration += 1
        out = {name: float(v.detach()) for name, v in losses.items()}
        out.update(grad_norm=float(gnorm), window=float(n))
        self.recent = (self.recent + [out])[-RECENT:]
        return out

    def state_dict(self) -> dict[str, Any]:
        return {
            "fingerprint": self.fingerprint, "iteration": self.iteration, "model": self.sim.state_dict(),
            "trajectories": None if self.traj is None else self.traj.state_dict(),
            "optim": self.optim.state_dict(), "sched": self.sched.state_dict(), "gen": self.gen.get_state(),
            "cursors": [{"r": c.r, "u": c.u, "hist": c.hist, "frame": c.frame} for c in self.cursors],
            "recent": self.recent,
        }

    def load_state_dict(self, sd: dict[str, Any], source: Path) -> None:
        if sd.get("fingerprint") != self.fingerprint:
            raise SmagaError(f"{source}: checkpoint of another configuration or input")
        self.sim.load_state_dict(sd["model"])
        if self.traj is not None:
            self.traj.load_state_dict(sd["trajectories"])
        self.optim.load_state_dict(sd["optim"])
        self.sched.load_state_dict(sd["sched"])
        self.gen.set_state(sd["gen"])
        self.cursors = [State(c["r"], c["u"], c["hist"], int(c["frame"])) for c in sd["cursors"]]
        self.iteration = int(sd["iteration"])
        self.recent = [dict(h) for h in sd["recent"]]

    def save(self, path: Path) -> None:
        save_torch(path, self.state_dict())  # the bytes repeat run to run, resumed or not

    def try_resume(self, path: Path) -> bool:
        """Load `path` if it is a checkpoint of this very run; a stale one (other config/input) is ignored, an
        unreadable one (corrupt, or holding anything but tensors and plain containers) stops the stage."""
        if not path.is_file():
            return False
        try:  # weights_only: a crafted checkpoint cannot run code on resume
            sd = torch.load(path, weights_only=True)
        except Exception as err:  # noqa: BLE001 - torch raises many types for a corrupt or unsafe file
            first = (str(err).strip().splitlines() or [""])[0]
            raise SmagaError(f"{path}: unreadable checkpoint ({type(err).__name__}: {first}); delete it to "
                             "train from scratch") from None
        try:
            self.load_state_dict(sd, path)
        except SmagaError:
            return False
        return True


def fit(trainer: Trainer, work: Path, live_dir: Path | None, stop_after: int | None = None,
        progress: bool = True) -> list[dict[str, float]]:
    """Train to `cfg.train.iterations` (or stop after `stop_after` more, as an interruption would), resuming from
    the state saved in the folder `work` when it belongs to this run. Logs to DVCLive in `live_dir` (None: no
    log), saved with each checkpoint. Returns this call's history."""
    from tqdm import tqdm

    t = trainer.cfg.train
    resumed = trainer.try_resume(work / STATE / CHECKPOINT)
    live = None
    if live_dir is not None:
        from dvclive import Live

        if resumed:
            restore_log(work, live_dir)
        else:
            shutil.rmtree(live_dir, ignore_errors=True)
        # the stage's dvc.yaml entry declares the log's metrics and plots (DVCLive in a pipeline): dvcyaml=True
        # would rewrite the committed dvc.yaml on every run
        live = Live(dir=str(live_dir), dvcyaml=False, save_dvc_exp=False, resume=resumed)
    end = t.iterations if stop_after is None else min(t.iterations, trainer.iteration + stop_after)
    history = []
    bar = tqdm(total=end, initial=trainer.iteration, disable=not progress, desc="train-smad")
    while trainer.iteration < end:
        losses = trainer.step()
        history.append(losses)
        bar.update(1)
        bar.set_postfix(rgb=f"{losses['rgb']:.4f}", win=int(losses["window"]))
        if live is not None and (trainer.iteration % t.log_every == 0 or trainer.iteration == end):
            live.step = trainer.iteration  # the iteration, also after a resume
            for name, value in losses.items():
                live.log_metric(f"train/{name}", value)
            live.make_summary()
        if trainer.iteration % t.checkpoint_every == 0 or trainer.iteration == end:
            save_state(work, trainer.save, live_dir)
    bar.close()
    if live is not None:
        live.end()
    return history
