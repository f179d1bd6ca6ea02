"""How much any deformer could gain: a trained SMAD model's nodes moved by the ground-truth motion.

`smaga experiment headroom [--modes A,B] [--epochs E] [--k K] [--threads T] [--json] [overrides ...]` scores
the trained model's node Gaussians moved by the ground-truth surface motion of a synthetic subject instead of
its own rollout.

Each node follows the rigid motion of its k nearest ground-truth vertices (body and garment, canonical frame
-> frame t, Kabsch). Because a model's appearance is co-adapted to its own motion, every mode refits the
per-node colour, opacity and scale on the training frames under the motion it is scored with (the same
optimiser and steps for every mode), so the modes differ only in the motion. Modes:

  model       the model's own rollout (what `train-smad` renders; the baseline of the differences)
  gt          every node on the ground-truth motion
  gt_body     body nodes on the ground truth, garment nodes as the model moves them
  gt_garment  garment nodes on the ground truth, body nodes as the model moves them

A suffix `@s` (0 < s <= 1, e.g. `gt_garment@0.5`) moves the mode's nodes only the share s of the way from the
model's position to the ground truth's: how the PSNR grows as a deformer's error shrinks. Every row also
reports the median distance of the garment and body nodes from the ground-truth motion per split (mm).

A node is a garment node when its nearest ground-truth vertex at the canonical frame is a garment vertex.
Orientations are the model's in every mode. See docs/experiments/smad-headroom.md.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field

import numpy as np
import torch
from scipy.spatial import cKDTree
from torch import Tensor

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.evaluate import psnr
from smaga.graph import graph_path, load_graph
from smaga.io.subject import PreparedSubject
from smaga.smad import build_model, camera_tensors, clip_of, rollout_sequence, train_clips

MODES = ("model", "gt", "gt_body", "gt_garment")
SPLITS = ("train", "test_pose", "test_view", "ood")


@dataclass
class Config:
    """The experiment's own options (its flags); the pipeline's config comes from the trailing overrides."""

    modes: list[str] = field(default_factory=lambda: list(MODES))  # MODE or MODE@share, scored in this order
    epochs: int = 6  # appearance refit passes over the training frames
    k: int = 8  # ground-truth vertices each node follows
    threads: int = 2  # torch intra-op threads
    json: bool = False  # print one JSON object instead of a table
    overrides: list[str] = field(default_factory=list)  # pipeline overrides, e.g. paths.root=DIR subject=dress

    def check(self) -> None:
        if self.epochs <= 0 or self.k <= 0 or self.threads <= 0:
            raise SmagaError("experiment headroom: --epochs, --k and --threads must be positive")
        for m in self.modes:
            parse_mode(m)


def kabsch(P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares rigid maps of point sets P -> Q [M, k, 3]: R [M, 3, 3] (proper rotations), t [M, 3]."""
    assert P.shape == Q.shape and P.ndim == 3 and P.shape[2] == 3, f"P {P.shape}, Q {Q.shape}: expected [M, k, 3]"
    pc, qc = P.mean(1, keepdims=True), Q.mean(1, keepdims=True)
    U, _, Vt = np.linalg.svd(np.einsum("mki,mkj->mij", P - pc, Q - qc))
    V = np.swapaxes(Vt, 1, 2)
    d = np.sign(np.linalg.det(V @ np.swapaxes(U, 1, 2)))  # -1: a reflection, flip the weakest axis
    D = np.broadcast_to(np.eye(3), (len(P), 3, 3)).copy()
    D[:, 2, 2] = d
    R = V @ D @ np.swapaxes(U, 1, 2)
    return R, qc[:, 0] - np.einsum("mij,mj->mi", R, pc[:, 0])


@dataclass
class SurfaceMotion:
    """Nodes [M, 3] at the canonical frame attached to their k nearest ground-truth vertices."""

    x0: np.ndarray  # [M, 3]
    neighbours: np.ndarray  # [M, k] vertex indices
    garment: np.ndarray  # [M] bool: nearest vertex is a garment vertex
    vertices: np.ndarray  # [F, N, 3] body then garment vertices of every frame
    canonical: int  # global frame of x0

    @staticmethod
    def attach(x0: np.ndarray, body: np.ndarray, garment: np.ndarray, canonical: int, k: int) -> "SurfaceMotion":
        verts = np.concatenate([body, garment], 1).astype(np.float64)
        _, nn = cKDTree(verts[canonical]).query(x0, k=k)
        nn = nn.reshape(len(x0), -1)
        return SurfaceMotion(np.asarray(x0, np.float64), nn, nn[:, 0] >= body.shape[1], verts, canonical)

    def at(self, frame: int) -> np.ndarray:
        """[M, 3] node positions at a global frame."""
        R, t = kabsch(self.vertices[self.canonical][self.neighbours], self.vertices[frame][self.neighbours])
        return np.einsum("mij,mj->mi", R, self.x0) + t


def parse_mode(mode: str) -> tuple[str, float]:
    """'gt_garment@0.5' -> ('gt_garment', 0.5); a mode without a share moves its nodes the whole way (1.0)."""
    name, at, share = mode.partition("@")
    if name not in MODES:
        raise SmagaError(f"experiment headroom: unknown mode '{name}' (one of {', '.join(MODES)})")
    try:
        s = float(share) if at else 1.0
    except ValueError:
        s = float("nan")
    if not 0.0 < s <= 1.0:
        raise SmagaError(f"experiment headroom: mode '{mode}': the share after '@' must be a number in (0, 1]")
    return name, s


def mix(mode: str, model: Tensor, gt: Tensor, garment: Tensor) -> Tensor:
    """The node positions [M, 3] a mode scores: the model's, the ground truth's, or one per node group."""
    name, share = parse_mode(mode)
    toward = model + share * (gt - model)
    if name == "model":
        return model
    if name == "gt":
        return toward
    if name == "gt_body":
        return torch.where(garment[:, None], model, toward)
    return torch.where(garment[:, None], toward, model)  # gt_garment


def node_errors(pos: list[Tensor], gt: list[Tensor], garment: Tensor) -> dict[str, float]:
    """Median distance (mm) of the garment and the body nodes from the ground-truth motion over frames."""
    d = torch.stack([(p - g).norm(dim=1) for p, g in zip(pos, gt)]) * 1000.0  # [F, M]
    med = lambda x: float(x.median()) if x.numel() else float("nan")  # noqa: E731
    return {"garment_mm": med(d[:, garment]), "body_mm": med(d[:, ~garment])}


class Appearance(torch.nn.Module):
    """Per-node colour, opacity and scale, refitted under a given motion (orientation and positions given)."""

    def __init__(self, colours: Tensor, opacities: Tensor, scales: Tensor) -> None:
        super().__init__()
        self.colours = torch.nn.Parameter(colours.detach().clone())
        self.logits = torch.nn.Parameter(torch.logit(opacities.detach().clamp(1e-4, 1 - 1e-4)))
        self.log_scales = torch.nn.Parameter(scales.detach().clamp_min(1e-6).log())

    def render(self, means: Tensor, quats: Tensor, viewmats: Tensor, Ks: Tensor, w: int, h: int, render_cfg) -> Tensor:
        from smaga.render import render

        return render(means, quats, self.log_scales.exp(), torch.sigmoid(self.logits), self.colours, viewmats, Ks,
                      w, h, config=render_cfg).image


def fit(app: Appearance, frames: list[tuple[Tensor, Tensor, Tensor, Tensor, Tensor]], w: int, h: int, render_cfg,
        epochs: int, seed: int) -> float:
    """L1 fit of the appearance on frames (means, quats, viewmats, Ks, target [C, H, W, 3]); last epoch's mean L1."""
    opt = torch.optim.Adam([{"params": [app.colours], "lr": 0.01}, {"params": [app.logits], "lr": 0.05},
                            {"params": [app.log_scales], "lr": 0.01}])
    gen = torch.Generator().manual_seed(seed)
    last = float("nan")
    for _ in range(epochs):
        losses = []
        for i in torch.randperm(len(frames), generator=gen).tolist():
            means, quats, vm, K, target = frames[i]
            loss = (app.render(means, quats, vm, K, w, h, render_cfg) - target).abs().mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            losses.append(float(loss.detach()))
        last = float(np.mean(losses))
    return last


def _check_gt(subject: PreparedSubject) -> None:
    if not subject.has_gt():
        raise SmagaError(f"{subject.root / 'gt'}: experiment headroom needs a synthetic subject's ground truth")


def run(cfg: SmagaConfig, exp: Config) -> dict[str, dict[str, float]]:
    """PSNR (dB) per mode and split of the trained `cfg.smad.method` model, every mode's appearance refitted."""
    exp.check()  # before any work
    modes, epochs, k = exp.modes, exp.epochs, exp.k
    name = cfg.subject.name
    subject = PreparedSubject(cfg.paths.prepared(name))
    _check_gt(subject)
    weights = cfg.paths.models(cfg.smad.method, name) / "model.pt"
    if not weights.is_file():
        raise SmagaError(f"{weights}: no trained model (run `smaga train-smad`)")
    clips = train_clips(subject, "cpu")
    sim = build_model(cfg.smad, load_graph(graph_path(cfg.paths, name)), subject, [c.clip for c in clips], cfg.seed, "cpu")
    sim.load_state_dict(torch.load(weights, map_location="cpu", weights_only=True)["model"])
    splits = {s: subject.splits()[s] for s in SPLITS if s in subject.splits()}
    rolled: dict[int, tuple[Tensor, Tensor]] = {}  # global frame -> the model's means, quats
    start = None  # the decoded Gaussians at the canonical frame: the rest start of the first training clip
    for s, split in splits.items():
        for seq in split.sequences:
            clip = clip_of(subject, seq, "cpu")
            gs = rollout_sequence(sim, clip.drv)
            rolled |= {t: (gs[t - clip.first].means, gs[t - clip.first].quats) for t in seq.frames}
            if start is None and s == "train":  # clips[0] is this sequence (train_clips keeps the split's order)
                assert clip.first == clips[0].clip.first, (clip.first, clips[0].clip.first)
                start = gs[0]
    assert start is not None, "train_clips found a train split"
    surface = SurfaceMotion.attach(start.means.numpy(), np.asarray(subject.gt("body_vertices")),
                                   np.asarray(subject.gt("garment_vertices")), clips[0].clip.first, k)
    garment = torch.as_tensor(surface.garment)
    gt_pos = {t: torch.as_tensor(surface.at(t), dtype=torch.float32) for t in rolled}
    cams = subject.cameras()
    # per split, loaded once for every mode: (frame, viewmats, Ks, targets [C, H, W, 3]) and the image size
    views: dict[str, tuple[list[tuple[int, Tensor, Tensor, Tensor]], int, int]] = {}
    for s, split in splits.items():
        vm, K, w, h = camera_tensors(cams, split.cameras, split.frames, "cpu")
        views[s] = ([(t, vm, K[i], torch.as_tensor(np.stack([subject.frame(c, t) for c in split.cameras])))
                     for i, t in enumerate(split.frames)], w, h)
    results: dict[str, dict[str, float]] = {}
    for mode in modes:
        def frames_of(s: str) -> list[tuple[Tensor, Tensor, Tensor, Tensor, Tensor]]:
            return [(mix(mode, rolled[t][0], gt_pos[t], garment), rolled[t][1], vm, K, target)
                    for t, vm, K, target in views[s][0]]

        app = Appearance(start.colours, start.opacities, start.scales)
        _, w, h = views["train"]
        row = {"train_l1": fit(app, frames_of("train"), w, h, cfg.render, epochs, cfg.seed)}
        with torch.no_grad():
            for s in splits:
                _, w, h = views[s]
                ts = [t for t, *_ in views[s][0]]
                errors = node_errors([mix(mode, rolled[t][0], gt_pos[t], garment) for t in ts],
                                     [gt_pos[t] for t in ts], garment)
                row |= {f"{s}_{k}": v for k, v in errors.items()}
                scores = [psnr(im.clamp(0, 1).numpy(), tgt.numpy()[c])
                          for means, quats, vm, K, tgt in frames_of(s)
                          for c, im in enumerate(app.render(means, quats, vm, K, w, h, cfg.render))]
                row[s] = float(np.mean(scores))
        results[mode] = row
    results["nodes"] = {"total": float(len(garment)), "garment": float(garment.sum())}
    return results


def parse_args(argv: list[str]) -> Config:
    p = argparse.ArgumentParser(prog="smaga experiment headroom",
                                description="a trained SMAD model's nodes on the ground-truth motion (synthetic subjects)")
    p.add_argument("--modes", default=",".join(MODES), help="motions scored, comma-separated; MODE@s moves the "
                   "nodes the share s toward the ground truth")
    p.add_argument("--epochs", type=int, default=Config.epochs, help="appearance refit passes over the training frames")
    p.add_argument("--k", type=int, default=Config.k, help="ground-truth vertices each node follows")
    p.add_argument("--threads", type=int, default=Config.threads, help="torch intra-op threads")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("overrides", nargs="*", help="config overrides, e.g. paths.root=DIR subject=skirt_long")
    a = p.parse_args(argv)
    return Config(modes=[m for m in a.modes.split(",") if m], epochs=a.epochs, k=a.k, threads=a.threads,
                  json=a.json, overrides=list(a.overrides))


def main(argv: list[str]) -> None:
    from smaga.experiments.cli import pipeline_config, print_json

    exp = parse_args(argv)
    exp.check()
    cfg = pipeline_config("headroom", exp.overrides, exp.threads)
    torch.manual_seed(0)
    res = run(cfg, exp)
    if exp.json:
        return print_json(res)
    nodes = res.pop("nodes")
    print(f"{int(nodes['total'])} nodes, {int(nodes['garment'])} on the garment; PSNR (dB), difference to `model`; "
          "median node error on test_pose (mm)")
    base = res.get("model")
    for mode, row in res.items():
        cells = [f"{s} {row[s]:6.2f}" + (f" ({row[s] - base[s]:+.2f})" if base and mode != "model" else "")
                 for s in SPLITS if s in row]
        g, b = (row.get(f"test_pose_{k}_mm", float("nan")) for k in ("garment", "body"))
        print(f"{mode:>15}: " + "  ".join(cells) + f"  | garment {g:5.1f} body {b:5.1f}")
