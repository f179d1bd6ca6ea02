"""Which deformer dynamics carry the garment: fitted to the ground-truth node motion, rolled out on test_pose.

`smaga experiment dynamics [--learners L1,L2] [--iterations N] [--window W] [--prior-hz F] [--k K]
[--threads T] [--json] [overrides ...]` needs no renderer and no trained model: it builds the graph of the
subject's PGI Gaussians with the pipeline's `graph` settings (`graph.n_nodes=1000` for a coarse one) and the
deformer of its `smad` settings, ties every node to its k nearest ground-truth vertices at the canonical frame
(rigid fit of those vertices at every frame, as `experiment headroom`), and fits on the training sequences:

  skinning  the nodes' skinning weights, least squares on the true node positions (the best LBS of the nodes;
            every other learner drives from it, and its residual is zero)
  prior     the physical prior alone, one damped pendulum per node on its driving position:
            r'' = -g_i a_drv_i - k_i r - gamma_i r' (semi-implicit Euler, as train-smad integrates), with
            g_i, k_i, gamma_i fitted through whole-sequence rollouts (natural frequency from --prior-hz)
  gnn       the `smad` deformer itself (its gate, pin-damper, prior forces, messages, as configured), trained on
            the true residual through W-frame windows started from the true state (truncated BPTT)

then rolls every learner out from rest over every sequence of train, test_pose and ood, driven only by the
poses. It reports the median distance of the garment (and body) nodes from the true motion on the scored
frames, and the garment figure as a share of skinning's. A diagnostic only: the ground truth it reads is what
no training stage may read. Figures: docs/experiments/smad-dynamics-diagnostic.md.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import Tensor

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.experiments.dynamics_fit import (Motion, fit_gnn, fit_prior, fit_skinning, residual_targets,
                                            rollout_gnn)
from smaga.experiments.headroom import SurfaceMotion
from smaga.io.subject import PreparedSubject

LEARNERS = ("skinning", "prior", "gnn")
SPLITS = ("train", "test_pose", "ood")


@dataclass
class Config:
    """The experiment's own options (its flags); the pipeline's config comes from the trailing overrides."""

    learners: list[str] = field(default_factory=lambda: list(LEARNERS))
    iterations: int = 300  # gnn: optimiser steps (one window each)
    window: int = 16  # gnn: frames per training window
    prior_iterations: int = 150  # prior: optimiser steps (one rollout of every training sequence each)
    prior_hz: float = 0.7  # prior: initial natural frequency (a 0.55 m skirt swings like a ~0.7 Hz pendulum)
    k: int = 8  # ground-truth vertices each node follows
    threads: int = 2  # torch intra-op threads
    json: bool = False  # print one JSON object instead of a table
    overrides: list[str] = field(default_factory=list)  # pipeline overrides, e.g. graph.n_nodes=1000

    def check(self) -> None:
        bad = [name for name in self.learners if name not in LEARNERS]
        if bad:
            raise SmagaError(f"experiment dynamics: unknown learner '{bad[0]}' (one of {', '.join(LEARNERS)})")
        if min(self.iterations, self.window, self.prior_iterations, self.k, self.threads) <= 0:
            raise SmagaError("experiment dynamics: --iterations, --window, --prior-iterations, --k and --threads "
                             "must be positive")
        if not self.prior_hz > 0:
            raise SmagaError(f"experiment dynamics: --prior-hz {self.prior_hz} must be positive")


def load_motions(cfg: SmagaConfig, subject: PreparedSubject, k: int):
    """The deformer (untrained), its graph, and every sequence of train / test_pose / ood with the nodes'
    true positions [T, M, 3] (world), plus the garment mask [M] of the nodes."""
    from smaga.graph import build_graph, read_canonical
    from smaga.smad import build_model, clip_of

    name = cfg.subject.name
    g = cfg.graph
    graph = build_graph(read_canonical(cfg.paths.canonical(name) / "gaussians.ply"), g.n_nodes, g.k, g.symmetric,
                        g.rho_a_scale)
    splits = subject.splits()
    seqs = [(s, seq) for s in SPLITS if s in splits for seq in splits[s].sequences]
    clips = {(s, seq.name): clip_of(subject, seq, "cpu") for s, seq in seqs}
    train = [clips[(s, seq.name)] for s, seq in seqs if s == "train"]
    if not train:
        raise SmagaError(f"{subject.root / 'splits.json'}: no train sequences")
    sim = build_model(cfg.smad, graph, subject, train, cfg.seed, "cpu")
    surface = SurfaceMotion.attach(np.asarray(graph.nodes.means), np.asarray(subject.gt("body_vertices")),
                                   np.asarray(subject.gt("garment_vertices")), train[0].first, k)
    motions = []
    for s, seq in seqs:
        clip = clips[(s, seq.name)]
        T = clip.drv.n_frames
        true = np.stack([surface.at(clip.first + t) for t in range(T)])
        scored = set(seq.scored)
        motions.append(Motion(s, seq.name, clip.drv, torch.as_tensor(true, dtype=torch.float32),
                              torch.tensor([clip.first + t in scored for t in range(T)])))
    return sim, motions, torch.as_tensor(surface.garment)


def node_errors(residual: Tensor, target: Tensor, scored: Tensor, garment: Tensor) -> tuple[Tensor, Tensor]:
    """Distances (m) of the garment and the body nodes from the true motion on the scored frames, flattened.

    r and r* are root-frame offsets from the same driving position, so |r - r*| is the world distance."""
    d = (residual - target).norm(dim=-1)[scored]  # [F, M]
    return d[:, garment].reshape(-1), d[:, ~garment].reshape(-1)


def score(rolled: dict[str, list[Tensor]], motions: list[Motion], garment: Tensor) -> dict[str, dict[str, float]]:
    """Per learner and split: median garment / body node error (mm), the garment one over skinning's, and the
    largest residual of any node (mm; a bounded rollout keeps it under smad.max_residual)."""
    out: dict[str, dict[str, float]] = {}
    for learner, residuals in rolled.items():
        row: dict[str, float] = {}
        for s in SPLITS:
            pairs = [(r, m) for r, m in zip(residuals, motions) if m.split == s]
            if not pairs:
                continue
            gar, body = zip(*(node_errors(r, m.target, m.scored, garment) for r, m in pairs))
            row[f"{s}_garment_mm"] = 1000.0 * float(torch.cat(gar).median())
            row[f"{s}_body_mm"] = 1000.0 * float(torch.cat(body).median()) if (~garment).any() else float("nan")
            row[f"{s}_max_residual_mm"] = 1000.0 * max(float(r.norm(dim=-1).max()) for r, _ in pairs)
        out[learner] = row
    base = out.get("skinning")
    for learner, row in out.items():
        for s in SPLITS:
            if base and f"{s}_garment_mm" in row:
                row[f"{s}_garment_vs_skinning"] = row[f"{s}_garment_mm"] / base[f"{s}_garment_mm"]
    return out


def run(cfg: SmagaConfig, exp: Config) -> dict:
    """Fit each learner on the training sequences and score its rollouts (the module docstring)."""
    exp.check()
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    if not subject.has_gt():
        raise SmagaError(f"{subject.root / 'gt'}: experiment dynamics needs a synthetic subject's ground truth")
    t0 = time.perf_counter()
    sim, motions, garment = load_motions(cfg, subject, exp.k)
    train = [m for m in motions if m.split == "train"]
    seconds = {"load": time.perf_counter() - t0}
    t0 = time.perf_counter()
    skin_mm = fit_skinning(sim, train)  # every learner drives from these weights
    residual_targets(sim, motions)
    seconds["skinning"] = time.perf_counter() - t0
    rolled: dict[str, list[Tensor]] = {"skinning": [torch.zeros_like(m.target) for m in motions]}
    fitted: dict[str, dict[str, float]] = {"skinning": {"fit_rmse_mm": skin_mm}}
    if "prior" in exp.learners:
        t0 = time.perf_counter()
        prior, fitted["prior"] = fit_prior(train, exp.prior_hz, cfg.smad.physics.damping_ratio, exp.prior_iterations)
        with torch.no_grad():
            rolled["prior"] = [prior.rollout(m.a_drv, m.drv.dt) for m in motions]
        seconds["prior"] = time.perf_counter() - t0
    if "gnn" in exp.learners:
        t0 = time.perf_counter()
        fitted["gnn"] = fit_gnn(sim, train, exp.iterations, exp.window, cfg.seed)
        rolled["gnn"] = [rollout_gnn(sim, m) for m in motions]
        seconds["gnn"] = time.perf_counter() - t0
    rows = score({k: v for k, v in rolled.items() if k in exp.learners}, motions, garment)
    for learner, row in rows.items():
        row |= fitted.get(learner, {})
    return {"learners": rows, "nodes": {"total": int(len(garment)), "garment": int(garment.sum())},
            "seconds": seconds}


def parse_args(argv: list[str]) -> Config:
    p = argparse.ArgumentParser(prog="smaga experiment dynamics",
                                description="deformer dynamics fitted to the true node motion, no rendering")
    p.add_argument("--learners", default=",".join(LEARNERS), help="comma-separated, of " + ", ".join(LEARNERS))
    p.add_argument("--iterations", type=int, default=Config.iterations, help="gnn: optimiser steps")
    p.add_argument("--window", type=int, default=Config.window, help="gnn: frames per training window")
    p.add_argument("--prior-iterations", type=int, default=Config.prior_iterations, help="prior: optimiser steps")
    p.add_argument("--prior-hz", type=float, default=Config.prior_hz, help="prior: initial natural frequency")
    p.add_argument("--k", type=int, default=Config.k, help="ground-truth vertices each node follows")
    p.add_argument("--threads", type=int, default=Config.threads, help="torch intra-op threads")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("overrides", nargs="*", help="config overrides, e.g. paths.root=DIR graph.n_nodes=1000")
    a = p.parse_args(argv)
    learners = [x for x in a.learners.split(",") if x]
    return Config(learners=["skinning", *(x for x in learners if x != "skinning")], iterations=a.iterations,
                  window=a.window, prior_iterations=a.prior_iterations, prior_hz=a.prior_hz, k=a.k,
                  threads=a.threads, json=a.json, overrides=list(a.overrides))


def main(argv: list[str]) -> None:
    from smaga.experiments.cli import pipeline_config, print_json

    exp = parse_args(argv)
    exp.check()
    cfg = pipeline_config("dynamics", exp.overrides, exp.threads)
    res = run(cfg, exp)
    if exp.json:
        return print_json(res)
    n = res["nodes"]
    print(f"{n['total']} nodes, {n['garment']} on the garment; median node error on the scored frames (mm), "
          "garment / skinning's in brackets")
    for learner, row in res["learners"].items():
        cells = [f"{s} {row[f'{s}_garment_mm']:6.1f} ({row.get(f'{s}_garment_vs_skinning', 1.0):.2f})"
                 f" body {row[f'{s}_body_mm']:5.1f}" for s in SPLITS if f"{s}_garment_mm" in row]
        print(f"{learner:>9}: " + "  ".join(cells))
