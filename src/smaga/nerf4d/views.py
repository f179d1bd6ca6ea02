"""The training views of the 4D NeRF and their rays: pixel rays per view, the hull's depth range per pixel, the
pixels worth a ray, and each view's heading in the canonical body frame (what the batches and distill's
silhouette test weigh the views by)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from smaga.errors import SmagaError
from smaga.io.subject import Camera, PreparedSubject
from smaga.nerf4d.hull import Grid, depth_ranges
from smaga.nerf4d.warp import SkeletonWarp


@dataclass
class Views:
    """The training views: one (camera, frame) pair each; `times` index the warp's frames."""

    cams: list[Camera]  # [V]
    times: torch.Tensor  # [V] long
    rgb: torch.Tensor  # [V, H, W, 3] sRGB in [0, 1]
    mask: torch.Tensor  # [V, H, W] in [0, 1]
    origins: torch.Tensor  # [V, 3] camera centres
    dirs: torch.Tensor  # [V, H*W, 3] pixel rays with camera z = 1 (depth parametrisation)

    def __len__(self) -> int:
        return len(self.cams)

    def to(self, device: torch.device) -> "Views":
        """A copy with every tensor on `device` (the cameras stay numpy)."""
        return Views(self.cams, self.times.to(device), self.rgb.to(device), self.mask.to(device),
                     self.origins.to(device), self.dirs.to(device))

    def select(self, used: list[int]) -> "Views":
        """The sub-list `used` (indices into these views)."""
        return Views([self.cams[v] for v in used], self.times[used], self.rgb[used], self.mask[used],
                     self.origins[used], self.dirs[used])


def pixel_dirs(cam: Camera) -> tuple[torch.Tensor, torch.Tensor]:
    """Camera centre [3] and world ray directions [H*W, 3] with unit camera depth, pixel centres at +0.5."""
    v, u = np.mgrid[0 : cam.height, 0 : cam.width] + 0.5
    pix = np.stack([u, v, np.ones_like(u)], -1).reshape(-1, 3) @ np.linalg.inv(cam.K).T
    R, t = cam.w2c[:3, :3], cam.w2c[:3, 3]
    return torch.as_tensor(-R.T @ t, dtype=torch.float32), torch.as_tensor(pix @ R, dtype=torch.float32)


def load_views(subject: PreparedSubject, warp: SkeletonWarp, cameras: list[str]) -> Views:
    """Every (camera, frame) of the training split, frames in the warp's order."""
    all_cams = subject.cameras()
    missing = [c for c in cameras if c not in all_cams]
    if missing:
        raise SmagaError(f"{subject.root / 'cameras.json'}: training cameras {missing} not defined")
    cams, times, rgb, mask, origins, dirs = [], [], [], [], [], []
    for cam in cameras:
        for i, t in enumerate(warp.frames):
            view = all_cams[cam].at(t)  # a camera that crops to the subject has its own intrinsics per frame
            o, d = pixel_dirs(view)
            cams.append(view)
            times.append(i)
            rgb.append(subject.frame(cam, t))
            m = subject.mask(cam, t)
            if m.shape != rgb[-1].shape[:2]:
                raise SmagaError(f"{subject.root}/masks/{cam}/{t:05d}.png: size {m.shape} != frame {rgb[-1].shape[:2]}")
            mask.append(m)
            origins.append(o)
            dirs.append(d)
    if len({r.shape for r in rgb}) != 1:
        raise SmagaError(f"{subject.root}/frames: training frames differ in size ({sorted({r.shape for r in rgb})})")
    return Views(cams, torch.as_tensor(times), torch.as_tensor(np.stack(rgb)), torch.as_tensor(np.stack(mask)),
                 torch.stack(origins), torch.stack(dirs))


def view_ranges(warp: SkeletonWarp, views: Views, grid: Grid, occ: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """near, far [V, H*W] depth range of the hull in every view (near > far where the hull is absent)."""
    x = grid.centres()[occ.flatten().cpu()].to(warp.joints_c.device)
    w = warp.canonical_weights(x)
    near, far = depth_ranges(lambda v: warp.forward(x, int(views.times[v]), w), views.cams,
                             radius=grid.voxel * math.sqrt(3) / 2)
    return near.flatten(1), far.flatten(1)


def ray_pools(views: Views, near: torch.Tensor, far: torch.Tensor) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """Per view: foreground pixels and background pixels that the hull covers (the only rays that matter)."""
    valid = (near < far).cpu()
    m = views.mask.flatten(1).cpu()
    fg = [torch.nonzero(valid[v] & (m[v] >= 0.5)).flatten() for v in range(len(views))]
    bg = [torch.nonzero(valid[v] & (m[v] < 0.5)).flatten() for v in range(len(views))]
    return fg, bg


def gather_rays(views: Views, vids: torch.Tensor, pix: torch.Tensor, near: torch.Tensor, far: torch.Tensor):
    """origins, dirs [Vb, R, 3], near, far [Vb, R], targets rgb [Vb, R, 3] and mask [Vb, R]."""
    vids, pix = vids.to(views.rgb.device), pix.to(views.rgb.device)
    Vb, R = pix.shape
    o = views.origins[vids][:, None].expand(Vb, R, 3)
    d = torch.gather(views.dirs[vids], 1, pix[..., None].expand(Vb, R, 3))
    rgb = torch.gather(views.rgb[vids].flatten(1, 2), 1, pix[..., None].expand(Vb, R, 3))
    mask = torch.gather(views.mask[vids].flatten(1), 1, pix)
    return o, d, torch.gather(near[vids], 1, pix), torch.gather(far[vids], 1, pix), rgb, mask


def view_headings(warp: SkeletonWarp, views: Views) -> torch.Tensor:
    """[V] azimuth (radians, about canonical +Z) of each view's optical axis in the canonical body frame: the
    camera's forward direction carried back by the inverse of the root's canonical -> frame rotation."""
    fwd = torch.as_tensor(np.stack([c.w2c[2, :3] for c in views.cams]), dtype=torch.float32)  # [V, 3] world
    R = warp.M[views.times.cpu(), warp.root, :3, :3].cpu()  # [V, 3, 3] canonical -> frame
    d = torch.einsum("vji,vj->vi", R, fwd)  # R^T fwd
    return torch.atan2(d[:, 0], d[:, 1])


def heading_weights(headings: torch.Tensor, bins: int, balance: float) -> torch.Tensor:
    """[V] drawing weights count^-balance, count = how many views share the view's sector (`bins` equal
    sectors of heading): at balance 1 every occupied sector is drawn equally often."""
    sector = ((headings + math.pi) / (2 * math.pi) * bins).floor().long().clamp(0, bins - 1)
    count = torch.bincount(sector, minlength=bins).float()
    return count[sector].pow(-balance)
