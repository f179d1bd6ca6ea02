"""The LBS avatar: canonical Gaussians on the body template, skinning weights, optional non-rigid offsets."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch
from torch import nn

from smaga.body.rotations import axis_angle_to_matrix, quat_to_matrix
from smaga.lbs.config import LbsConfig
from smaga.lbs.field import NonRigidOffsets, SkinningField
from smaga.lbs.skinning import blend, pose_gaussians
from smaga.lbs.template import Template, mean_spacing, sample_surface

# the per-Gaussian parameters; densification edits exactly these, in this order
GAUSSIAN_PARAMS = ("means", "log_scales", "quats", "opacity_logits", "color_logits")


class Posed(NamedTuple):
    """The avatar at one frame, ready for `smaga.render.render`."""

    means: torch.Tensor  # [N, 3] posed centres (world)
    opacities: torch.Tensor  # [N] in (0, 1)
    colors: torch.Tensor  # [N, 3] sRGB in (0, 1)
    covariances: torch.Tensor  # [N, 3, 3] A3 R S S^T R^T A3^T, rendered as it is (render's covars)
    weights: torch.Tensor  # [N, J] skinning weights used
    offsets: torch.Tensor  # [N, 3] non-rigid canonical offsets (zeros when disabled)
    reg_skinning: torch.Tensor  # [] mean ||w_field - w_template||^2 (0 unless the field is learned)
    reg_offsets: torch.Tensor  # [] mean ||dx||^2 / spacing^2 (0 when offsets are disabled)


class LbsAvatar(nn.Module):
    """Gaussians bound to a body template and posed by linear blend skinning (3DGS-Avatar / GART rigid path).

    Parameters per Gaussian: canonical centre, log-scale, quaternion (w x y z), opacity logit, colour logit.
    """

    def __init__(self, cfg: LbsConfig, template: Template, rng: np.random.Generator) -> None:
        super().__init__()
        self.template = template
        self.reg_samples = cfg.skinning.reg_samples
        g = cfg.gaussians
        points, _ = sample_surface(template.vertices, template.faces, g.n_init, rng)
        self.spacing = mean_spacing(points)
        N = points.shape[0]
        scale = np.log(g.init_scale_factor * self.spacing)
        logit = float(np.log(g.init_opacity / (1.0 - g.init_opacity)))
        self.means = nn.Parameter(torch.as_tensor(points, dtype=torch.float32))
        self.log_scales = nn.Parameter(torch.full((N, 3), scale, dtype=torch.float32))
        quats = torch.zeros(N, 4)
        quats[:, 0] = 1.0
        self.quats = nn.Parameter(quats)
        self.opacity_logits = nn.Parameter(torch.full((N,), logit))
        self.color_logits = nn.Parameter(torch.zeros(N, 3))  # grey 0.5 to start, as 3DGS's zero SH DC
        s = cfg.skinning
        self.field = (SkinningField(template, s.grid_resolution, s.padding, s.init_temperature)
                      if s.mode == "field" else None)  # fmt: skip
        J = template.weights.shape[1]
        n = cfg.non_rigid
        self.non_rigid = (NonRigidOffsets(J, n.hidden, n.layers, n.frequencies, n.pose_latent)
                          if n.enabled else None)  # fmt: skip

    @property
    def n_gaussians(self) -> int:
        return self.means.shape[0]

    def gaussian_params(self) -> dict[str, nn.Parameter]:
        return {name: getattr(self, name) for name in GAUSSIAN_PARAMS}

    def set_gaussian_params(self, params: dict[str, torch.Tensor]) -> None:
        """Replace every per-Gaussian parameter (after densification); all must share the new count."""
        counts = {name: t.shape[0] for name, t in params.items()}
        assert set(counts) == set(GAUSSIAN_PARAMS) and len(set(counts.values())) == 1, counts
        for name, value in params.items():
            setattr(self, name, value if isinstance(value, nn.Parameter) else nn.Parameter(value))

    def skinning_weights(self, points: torch.Tensor, step: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Weights [N, J] at canonical points [N, 3] and the field's regulariser (0 in nearest mode or eval).

        The regulariser looks the template weights up for every k-th Gaussian only (k = N / reg_samples,
        offset by `step`): the KD-tree query dominates otherwise, and the grid cells are shared anyway.
        """
        if self.field is None:
            return self.template.nearest_weights(points), points.new_zeros(())
        w = self.field(points)
        if not self.training:
            return w, points.new_zeros(())
        stride = max(1, points.shape[0] // self.reg_samples)
        sub = slice(step % stride, None, stride)
        target = self.template.nearest_weights(points[sub])
        return w, ((w[sub] - target) ** 2).sum(-1).mean()

    def forward(self, bones: torch.Tensor, local_rot: torch.Tensor, step: int = 0) -> Posed:
        """Pose the avatar.

        Args:
            bones: [J, 4, 4] canonical -> frame bone transforms (`skinning.bone_transforms`).
            local_rot: [J, 3, 3] the frame's local joint rotations (input of the non-rigid network).
            step: training iteration (picks the regulariser's subset of Gaussians).
        """
        J = self.template.weights.shape[1]
        assert bones.shape == (J, 4, 4), f"bones {tuple(bones.shape)} != ({J}, 4, 4)"
        assert local_rot.shape == (J, 3, 3), f"local_rot {tuple(local_rot.shape)} != ({J}, 3, 3)"
        means, log_scales, rotmats = self.means, self.log_scales, quat_to_matrix(self.quats)
        if self.non_rigid is None:
            dx = torch.zeros_like(means)
            reg_off = means.new_zeros(())
        else:
            dx, dls, drot = self.non_rigid(means, local_rot)
            means, log_scales = means + dx, log_scales + dls
            rotmats = axis_angle_to_matrix(drot) @ rotmats
            reg_off = (dx**2).sum(-1).mean() / self.spacing**2
        weights, reg_skin = self.skinning_weights(means, step)
        posed, cov = pose_gaussians(means, rotmats, log_scales.exp(), blend(weights, bones))
        return Posed(posed, torch.sigmoid(self.opacity_logits), torch.sigmoid(self.color_logits),
                     cov, weights, dx, reg_skin, reg_off)  # fmt: skip
