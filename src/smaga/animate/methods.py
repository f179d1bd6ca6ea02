"""The trained avatars an animation drives, each a stream of Gaussians frame by frame (memory flat in length).

Every method is loaded from the files its training stage wrote, and driven only by the new motion:
SMAD-family models (smad, smad_c0, an ablation row's models/<name>/) from model.pt rolled out from rest
(`smaga.smad.rollout_stream`), the LBS baseline from its checkpoint posed frame by frame.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException
from torch import Tensor

from smaga.animate.motion import DriveMotion
from smaga.body.rotations import matrix_to_quat, quat_multiply
from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.ply import GaussianPly
from smaga.io.subject import Poses, PreparedSubject

SH_C0 = 0.28209479177387814  # rgb = 0.5 + SH_C0 * f_dc: the colour of a degree-0 3DGS .ply
# z up -> y up: (x, y, z) -> (x, z, -y), a rotation about x (det +1), so quaternions compose with it
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


@dataclass
class Splats:
    """One frame of a method's Gaussians, as `smaga.render.render` takes them: quats and scales, or covariances."""

    means: Tensor  # [N, 3] world, metres
    opacities: Tensor  # [N] in (0, 1)
    colours: Tensor  # [N, 3] the renderer's colour (rgb = 0.5 + SH_C0 * f_dc)
    quats: Tensor | None = None  # [N, 4] w x y z
    scales: Tensor | None = None  # [N, 3] standard deviations
    covars: Tensor | None = None  # [N, 3, 3] (the LBS baseline's skinned covariances)

    def render(self, viewmat: Tensor, K: Tensor, width: int, height: int, config) -> np.ndarray:
        """[H, W, 3] float32 image in [0, 1] over black."""
        from smaga.render import render

        out = render(self.means, self.quats, self.scales, self.opacities, self.colours, viewmat, K, width, height,
                     config=config, covars=self.covars)
        return out.image.clamp(0, 1).cpu().numpy()

    def rotation_scales(self) -> tuple[Tensor, Tensor]:
        """quats [N, 4] and scales [N, 3]; from the covariance's eigen-decomposition when given as one."""
        if self.quats is not None and self.scales is not None:
            return torch.nn.functional.normalize(self.quats, dim=-1), self.scales
        assert self.covars is not None, "Splats need quats and scales, or covars"
        evals, evecs = torch.linalg.eigh(self.covars.double())
        evecs = evecs * torch.where(torch.linalg.det(evecs) < 0, -1.0, 1.0)[:, None, None]  # a rotation
        return matrix_to_quat(evecs).float(), evals.clamp_min(1e-18).sqrt().float()

    def to_ply(self, y_up: bool = False) -> GaussianPly:
        """The frame as a standard 3DGS .ply (degree-0 colour, opacity logit, log scales, w x y z)."""
        quats, scales = self.rotation_scales()
        means = self.means.detach().cpu().double().numpy()
        q = quats.detach().cpu().double()
        if y_up:
            means = means @ Z_UP_TO_Y_UP.T
            q = quat_multiply(matrix_to_quat(torch.from_numpy(Z_UP_TO_Y_UP))[None].expand_as(q), q)
        o = self.opacities.detach().cpu().double().clamp(1e-6, 1 - 1e-6).numpy()
        colours = self.colours.detach().cpu().double().numpy()
        return GaussianPly(means=means, sh_dc=(colours - 0.5) / SH_C0, sh_rest=np.zeros((len(means), 0, 3)),
                           opacity_logits=np.log(o / (1 - o)), log_scales=np.log(scales.detach().cpu().double().numpy()),
                           quats=q.numpy())


class SmadMethod:
    """A SMAD-family model (model.pt of `smaga train-smad`, with the SMAD settings it was trained with)."""

    def __init__(self, cfg: SmagaConfig, name: str, subject: PreparedSubject) -> None:
        from smaga.graph import graph_path, load_graph
        from smaga.smad import build_model, clip_of
        from smaga.smad.config import SmadConfig

        self.name, path = name, cfg.paths.models(name, subject.name) / "model.pt"
        doc = _load(path)
        try:
            smad = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(SmadConfig), doc["smad"]))
        except (KeyError, OmegaConfBaseException) as err:
            raise SmagaError(f"{path}: no usable SMAD settings ({type(err).__name__})") from None
        train = subject.splits().get("train")
        if train is None or not train.sequences:
            raise SmagaError(f"{subject.root / 'splits.json'}: no train split (SMAD's statistics come from it)")
        clips = [clip_of(subject, s, cfg.device) for s in train.sequences]
        graph = load_graph(graph_path(cfg.paths, subject.name))
        self.sim = build_model(smad, graph, subject, clips, cfg.seed, cfg.device)
        try:
            self.sim.load_state_dict(doc["model"])
        except (KeyError, RuntimeError) as err:
            first = (str(err).strip().splitlines() or [""])[0]
            raise SmagaError(f"{path}: does not fit the subject's graph and settings ({first})") from None
        self.sim.eval()
        self.device = cfg.device

    def frames(self, drive: DriveMotion, skeleton: Poses) -> Iterator[Splats]:
        from smaga.smad import rollout_stream
        from smaga.smad import make_driving

        drv = make_driving(skeleton.parents, skeleton.rest_joints, drive.rotations, drive.transl, drive.fps,
                           device=self.device)
        for g in rollout_stream(self.sim, drv):
            yield Splats(g.means, g.opacities, g.colours, quats=g.quats, scales=g.scales)


class LbsMethod:
    """The LBS baseline of `smaga train-lbs`: its Gaussians on the body template, posed frame by frame."""

    def __init__(self, cfg: SmagaConfig, subject: PreparedSubject) -> None:
        from smaga.lbs import TrainedLbs

        self.name, self.trained = "lbs", TrainedLbs(cfg, subject)

    def frames(self, drive: DriveMotion, skeleton: Poses) -> Iterator[Splats]:
        for posed in self.trained.frames(drive.rotations, drive.transl):
            yield Splats(posed.means, posed.opacities, posed.colors, covars=posed.covariances)


def _load(path: Path) -> dict:
    if not path.is_file():
        raise SmagaError(f"{path}: no trained model (run its training stage, or name another animate.methods)")
    try:  # weights_only: a model file cannot run code
        doc = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - torch raises many types for a corrupt or unsafe file
        first = (str(err).strip().splitlines() or [""])[0]
        raise SmagaError(f"{path}: unreadable model ({type(err).__name__}: {first})") from None
    if not isinstance(doc, dict):
        raise SmagaError(f"{path}: not a smaga model file")
    return doc


def load_method(cfg: SmagaConfig, name: str, subject: PreparedSubject) -> SmadMethod | LbsMethod:
    """A trained method by its models/ folder name ("lbs", "smad", "smad_c0", an ablation row's)."""
    if name == "lbs":
        return LbsMethod(cfg, subject)
    folder = cfg.paths.models(name, subject.name)
    if not folder.is_dir():
        raise SmagaError(f"animate.methods: no trained method '{name}' for {subject.name} ({folder} missing); "
                         f"trained: {trained_methods(cfg, subject.name) or 'none'}")
    return SmadMethod(cfg, name, subject)


def trained_methods(cfg: SmagaConfig, subject: str) -> list[str]:
    """The models/ folders holding a trained SMAD-family or LBS model of `subject`."""
    root = cfg.paths.base / "models"
    out = []
    for folder in sorted(root.glob(f"*/{subject}")):
        name = folder.parent.name
        if name == "lbs" and any(folder.glob("*.pt")) or name != "nerf4d" and (folder / "model.pt").is_file():
            out.append(name)
    return out
