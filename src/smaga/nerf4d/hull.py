"""A visual hull carved from the masks in canonical space, and the per-pixel depth range it gives each view.

Carving: a canonical voxel centre is warped to every view, projected, and tested against the view's mask
(dilated by a few pixels). It survives when it lands inside the mask (or outside the image, where the view
knows nothing) in at least `min_fraction` of the views: a strict intersection would cut away the parts of a
swinging garment that the skeleton warp does not explain. A body that turns in front of one camera carves
like a ring of cameras around a static body.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np
import torch
from scipy import ndimage

from smaga.errors import SmagaError
from smaga.io.subject import Camera
from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.warp import SkeletonWarp

if TYPE_CHECKING:
    from smaga.nerf4d.views import Views

_GROUND_SLACK = 0.05  # metres below z = 0 kept in the canonical box (feet, anti-aliased soles)


@dataclass
class Grid:
    """An axis-aligned voxel grid: voxel (i, j, k) has centre lo + (ijk + 0.5) * voxel."""

    lo: np.ndarray  # [3] metres
    voxel: float  # voxel side (metres)
    shape: tuple[int, int, int]

    @staticmethod
    def around(lo: np.ndarray, hi: np.ndarray, resolution: int) -> "Grid":
        """A grid covering [lo, hi] with `resolution` voxels along the longest side."""
        lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
        voxel = float((hi - lo).max()) / resolution
        shape = tuple(int(s) for s in np.maximum(np.ceil((hi - lo) / voxel - 1e-9), 1).astype(int))
        return Grid(lo=lo, voxel=voxel, shape=shape)  # type: ignore[arg-type]

    def centres(self) -> torch.Tensor:
        """[X*Y*Z, 3] float32 voxel centres, C order (x slowest)."""
        axes = [self.lo[a] + (np.arange(self.shape[a]) + 0.5) * self.voxel for a in range(3)]
        g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        return torch.as_tensor(g, dtype=torch.float32)

    def lookup(self, occupancy: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """Nearest-voxel value of a bool grid `occupancy` [X, Y, Z] at points [..., 3]; False outside."""
        assert occupancy.shape == self.shape, f"occupancy {tuple(occupancy.shape)} != {self.shape}"
        ijk = torch.floor((x - torch.as_tensor(self.lo, dtype=x.dtype, device=x.device)) / self.voxel).long()
        size = torch.as_tensor(self.shape, device=x.device)
        inside = ((ijk >= 0) & (ijk < size)).all(-1)
        ijk = torch.minimum(ijk.clamp_min(0), size - 1)
        return inside & occupancy[ijk[..., 0], ijk[..., 1], ijk[..., 2]]


def project(points: torch.Tensor, cam: Camera) -> tuple[torch.Tensor, torch.Tensor]:
    """World points [N, 3] -> pixel coordinates [N, 2] (pixel centres at +0.5) and camera depth z [N]."""
    assert points.ndim == 2 and points.shape[1] == 3, f"points {tuple(points.shape)} != [N, 3]"
    w2c = torch.as_tensor(cam.w2c, dtype=points.dtype)
    K = torch.as_tensor(cam.K, dtype=points.dtype)
    pc = points @ w2c[:3, :3].T + w2c[:3, 3]
    z = pc[:, 2]
    uv = (pc @ K.T)[:, :2] / z.clamp_min(1e-6)[:, None]
    return uv, z


def dilate_masks(masks: np.ndarray, pixels: int, threshold: float = 0.5) -> np.ndarray:
    """[V, H, W] soft masks -> [V, H, W] bool foreground grown by `pixels`. Foreground: mask >= threshold for a
    threshold of 0.5 or more (0.5: the mask's own edge), mask > threshold below it (0: any coverage)."""
    fg = masks >= threshold if threshold >= 0.5 else masks > threshold
    if pixels <= 0:
        return fg
    ball = ndimage.generate_binary_structure(2, 1)
    return np.stack([ndimage.binary_dilation(m, ball, iterations=pixels) for m in fg])


def mask_votes(
    points_at: Callable[[int], torch.Tensor],
    cams: list[Camera],
    masks: np.ndarray,
    dilate_px: int,
    mask_threshold: float = 0.5,
    weights: torch.Tensor | None = None,
) -> tuple[torch.Tensor, float]:
    """The views' votes for points being inside their masks: [P] float64 (the weights of the views that hold
    each point) and the weights' sum. Arguments as `carve`'s."""
    V = len(cams)
    assert masks.ndim == 3 and masks.shape[0] == V, f"masks {masks.shape} != [{V}, H, W]"
    w = torch.ones(V, dtype=torch.float64) if weights is None else torch.as_tensor(weights, dtype=torch.float64)
    assert w.shape == (V,), f"weights {tuple(w.shape)} != [{V}]"
    fg = torch.as_tensor(dilate_masks(masks, dilate_px, mask_threshold))
    votes = None
    for v, cam in enumerate(cams):
        uv, z = project(points_at(v), cam)
        px = torch.floor(uv).long()
        H, W = fg.shape[1:]
        seen = (z > 1e-6) & (px[:, 0] >= 0) & (px[:, 0] < W) & (px[:, 1] >= 0) & (px[:, 1] < H)
        hit = ~seen
        hit[seen] = fg[v, px[seen, 1], px[seen, 0]]
        votes = hit * w[v] if votes is None else votes + hit * w[v]
    assert votes is not None, "mask_votes needs at least one view"
    return votes, float(w.sum())


def held(votes: torch.Tensor, total: float, min_fraction: float) -> torch.Tensor:
    """[P] bool: `mask_votes`' points held by at least `min_fraction` of the views' total vote."""
    # at unit weights: integer votes >= min_fraction * V, the hull's test from its first version on
    return votes >= min_fraction * total - 1e-9


def carve(
    points_at: Callable[[int], torch.Tensor],
    cams: list[Camera],
    masks: np.ndarray,
    min_fraction: float,
    dilate_px: int,
    mask_threshold: float = 0.5,
    weights: torch.Tensor | None = None,
) -> torch.Tensor:
    """Carve a visual hull.

    Args:
        points_at: view index v -> [P, 3] world positions of the P candidate points at view v.
        cams: [V] the camera of each view.
        masks: [V, H, W] masks in [0, 1].
        min_fraction: share of views that must see a point inside the mask (points outside a view's image or
            behind its camera count as inside: that view cannot rule them out).
        dilate_px: mask dilation before the test.
        mask_threshold: foreground test of the soft masks (`dilate_masks`).
        weights: [V] each view's vote (all 1 when None): min_fraction is then a share of their sum.

    Returns:
        [P] bool occupancy.
    """
    return held(*mask_votes(points_at, cams, masks, dilate_px, mask_threshold, weights), min_fraction)


def depth_ranges(
    points_at: Callable[[int], torch.Tensor], cams: list[Camera], radius: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-pixel depth range of a point set (the hull's voxel centres) in every view.

    Each point stands for a ball of `radius` (half the voxel diagonal): its footprint is splatted by a
    min / max filter as wide as the largest projected radius, and the range grows by `radius` in depth.

    Returns:
        near [V, H, W], far [V, H, W] camera depths; near > far (inf, -inf) where no point projects.
    """
    nears, fars = [], []
    for v, cam in enumerate(cams):
        uv, z = project(points_at(v), cam)
        H, W = cam.height, cam.width
        px = torch.floor(uv).long()
        ok = (z > radius) & (px[:, 0] >= 0) & (px[:, 0] < W) & (px[:, 1] >= 0) & (px[:, 1] < H)
        flat = px[ok, 1] * W + px[ok, 0]
        near = torch.full((H * W,), float("inf")).scatter_reduce(0, flat, z[ok], "amin")
        far = torch.full((H * W,), float("-inf")).scatter_reduce(0, flat, z[ok], "amax")
        foot = float(cam.K[0, 0]) * radius / float(z[ok].min()) if bool(ok.any()) else 0.0
        size = 2 * int(np.ceil(foot)) + 1
        near = ndimage.minimum_filter(near.reshape(H, W).numpy(), size=size) - radius
        far = ndimage.maximum_filter(far.reshape(H, W).numpy(), size=size) + radius
        nears.append(torch.as_tensor(near))
        fars.append(torch.as_tensor(far))
    return torch.stack(nears), torch.stack(fars)


def build_hull(warp: SkeletonWarp, views: "Views", cfg: NeRF4DConfig) -> tuple[Grid, torch.Tensor]:
    """Canonical box around the canonical skeleton, carved by the masks; returns the grid and [X, Y, Z] bool."""
    j = warp.joints_c.numpy().astype(np.float64)
    lo, hi = j.min(0) - cfg.bbox_margin, j.max(0) + cfg.bbox_margin
    lo[2] = max(lo[2], -_GROUND_SLACK)
    grid = Grid.around(lo, hi, cfg.hull_resolution)
    x = grid.centres()
    w = warp.canonical_weights(x)
    occ = carve(lambda v: warp.forward(x, int(views.times[v]), w), views.cams, views.mask.numpy(),
                cfg.hull_min_fraction, cfg.hull_dilate_px, cfg.hull_mask_threshold)
    # one voxel of slack so nearest-voxel lookups never clip a surface lying on the hull's boundary
    occ = ndimage.binary_dilation(occ.reshape(grid.shape).numpy(), iterations=1)
    if not occ.any():
        raise SmagaError("nerf4d: the visual hull is empty (masks and skeleton disagree: check poses.npz and masks)")
    return grid, torch.as_tensor(occ)
