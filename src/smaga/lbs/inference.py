"""The trained LBS baseline as another tool drives it: loaded from its checkpoint, posed by any motion."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import torch

from smaga.body.rotations import axis_angle_to_matrix
from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.subject import Poses, PreparedSubject
from smaga.lbs.data import canonical_frame
from smaga.lbs.model import GAUSSIAN_PARAMS, LbsAvatar, Posed
from smaga.lbs.skinning import bone_transforms
from smaga.lbs.template import load_template

CHECKPOINT = "checkpoint.pt"  # the final checkpoint `smaga train-lbs` leaves in its model folder


class TrainedLbs:
    """`smaga train-lbs`'s avatar of a subject (the lbs settings of `cfg` must be those it was trained with)."""

    def __init__(self, cfg: SmagaConfig, subject: PreparedSubject) -> None:
        from smaga.template import template_file

        path = cfg.paths.models("lbs", subject.name) / CHECKPOINT
        sd = _state(path)
        self.poses = subject.poses()
        self.canonical = canonical_frame(subject, cfg.lbs.canonical_frame)
        template = load_template(template_file(cfg.paths.template(subject.name)), self.poses, self.canonical)
        model = LbsAvatar(cfg.lbs, template, np.random.default_rng(cfg.seed))
        try:
            model.set_gaussian_params({n: sd[n].clone() for n in GAUSSIAN_PARAMS})
            model.load_state_dict(sd)
        except (KeyError, TypeError, RuntimeError, AssertionError) as err:
            first = (str(err).strip().splitlines() or [""])[0]
            raise SmagaError(f"{path}: does not fit the lbs settings ({type(err).__name__}: {first})") from None
        self.model = model.to(cfg.device).eval()
        self.device = cfg.device

    @torch.no_grad()
    def frames(self, rotations: np.ndarray, transl: np.ndarray) -> Iterator[Posed]:
        """The avatar posed by each frame of a motion on the subject's skeleton (rotations [T, J, 3] local
        axis-angle, transl [T, 3]), one frame at a time; bones from the canonical frame (B = G_t G_c^-1)."""
        p = self.poses
        joined = Poses(p.joint_names, p.parents, p.rest_joints, np.concatenate([p.rotations, rotations]),
                       np.concatenate([p.transl, transl]))
        T0 = len(p.rotations)
        for k in range(len(rotations)):
            bones = bone_transforms(joined, [T0 + k], self.canonical)[0].to(self.device)
            local = axis_angle_to_matrix(torch.as_tensor(rotations[k], dtype=torch.float32)).to(self.device)
            yield self.model(bones, local)


def _state(path: Path) -> dict:
    if not path.is_file():
        raise SmagaError(f"{path}: no trained LBS baseline (run `smaga train-lbs`)")
    try:  # weights_only: a checkpoint cannot run code
        doc = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - torch raises many types for a corrupt or unsafe file
        first = (str(err).strip().splitlines() or [""])[0]
        raise SmagaError(f"{path}: unreadable checkpoint ({type(err).__name__}: {first})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("model"), dict):
        raise SmagaError(f"{path}: not a train-lbs checkpoint")
    return doc["model"]
