"""`smaga distill`: Personalised Gaussian Initialisation from the 4D NeRF, and the naked-template baseline.

Writes <root>/data/canonical/<subject>/:
  gaussians.ply      PGI: thresholded time-averaged density, clustered into at most N isotropic Gaussians
  template.ply       Gaussians sampled on the body mesh at the canonical frame (subjects with gt/ only)
  pgi_metrics.json   coverage / precision against gt/ and the 4D NeRF's silhouette IoU (subjects with gt/)
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import torch
from scipy.spatial import cKDTree

from smaga.config import SmagaConfig
from smaga.distill.config import DistillConfig
from smaga.distill.carve import carve_votes, carved, interior
from smaga.distill.depth import RayDepths, ray_depths, warp_of
from smaga.distill.depth_error import depth_metrics, signed_depth_errors
from smaga.distill.grid import (
    cluster_means,
    frame_samples,
    knn_scale,
    threshold_shell,
    time_averaged_density,
    voxel_clusters,
)
from smaga.distill.silhouette import silhouette_consistent
from smaga.distill.surface import coverage, dense_surface, precision, sample_surface
from smaga.errors import SmagaError
from smaga.io.atomic import atomic_dir
from smaga.io.ply import GaussianPly, write_ply
from smaga.io.subject import PreparedSubject
from smaga.nerf4d.hull import Grid
from smaga.nerf4d.model import CHECKPOINT, NeRF4D, load_checkpoint
from smaga.nerf4d.train import load_views
from smaga.nerf4d.stage import METRICS as NERF_METRICS
from smaga.synth.clothed import ClothedScene

_TEMPLATE_GREY = 0.5  # the template carries no appearance; the LBS baseline learns its colours
_SURFACE_SAMPLES = 200_000  # per mesh, for distances to the ground-truth surface
_SH_C0 = 0.28209479177387814  # degree-0 real spherical harmonic: rgb = 0.5 + C0 * f_dc


def near_surface(x: np.ndarray, surface: np.ndarray, band: float) -> np.ndarray:
    """[N] bool: points [N, 3] within `band` metres of a termination point [P, 3]."""
    if len(surface) == 0:
        return np.zeros(len(x), bool)
    dist, _ = cKDTree(surface).query(x, k=1, distance_upper_bound=band * 1.0001)
    return dist <= band


def distill_gaussians(model: NeRF4D, hull: Grid, hull_occ: torch.Tensor, c: DistillConfig,
                      device: str = "cpu", rays: RayDepths | None = None,
                      consistent: Callable[[torch.Tensor], torch.Tensor] | None = None) -> dict[str, np.ndarray]:
    """Canonical Gaussians of a trained model: means [K, 3], rgb [K, 3], scale [K] (isotropic, metres).

    rays: the training rays' termination points and depth maps; with c.surface_band > 0, thresholded voxels
    farther than the band from all the points are dropped, and with c.carve_margin > 0 those that enough views
    see through and, with c.hidden_fraction > 0, those hidden behind the surface in nearly every view
    (smaga.distill.carve).
    consistent: canonical points [N, 3] -> [N] bool, the silhouette test (smaga.distill.silhouette); voxels
    it rejects are dropped. None: no test.
    """
    hi = hull.lo + np.asarray(hull.shape) * hull.voxel
    grid = Grid.around(hull.lo, hi, c.grid_resolution)
    x = grid.centres()
    inside = hull.lookup(hull_occ, x)  # the NeRF never puts matter outside its hull
    times = frame_samples(model.n_times, c.time_samples)
    density = torch.zeros(x.shape[0])
    model = model.to(device)
    density[inside] = time_averaged_density(model, x[inside].to(device), times).cpu()
    keep = threshold_shell(density.reshape(grid.shape).numpy(), c.threshold, c.shell / grid.voxel).reshape(-1)
    if rays is not None and c.surface_band > 0 and keep.any():
        keep[np.flatnonzero(keep)] = near_surface(x[keep].numpy(), rays.points, c.surface_band)
    n_carved = n_interior = 0
    if rays is not None and c.carve_margin > 0 and keep.any():
        votes = carve_votes(model.cpu(), rays, hull, hull_occ, grid, c.carve_margin)
        drop = keep & carved(votes.free, votes.surface, c.carve_fraction).numpy()
        keep &= ~drop
        n_carved = int(drop.sum())
        if c.hidden_fraction > 0:
            drop = keep & interior(votes, c.hidden_fraction).numpy()
            keep &= ~drop
            n_interior = int(drop.sum())
        model = model.to(device)
    n_outside = 0
    if consistent is not None and keep.any():
        drop = np.flatnonzero(keep)[~consistent(x[keep]).numpy()]
        keep[drop] = False
        n_outside = len(drop)
    if not keep.any():
        raise SmagaError(
            f"distill: no voxel has time-averaged density above {c.threshold}/m (max {float(density.max()):.1f}/m)"
            f" within {c.surface_band} m of a ray's termination point, not carved ({n_carved} carved), not hidden"
            f" ({n_interior} interior) and inside the silhouettes ({n_outside} outside); lower distill.threshold,"
            " widen distill.surface_band, raise distill.carve_fraction or distill.hidden_fraction, lower"
            " distill.silhouette_fraction or train the 4D NeRF longer"
        )
    pts, w = x[keep], density[keep]
    with torch.no_grad():  # colour of the canonical frame (view 0): the pose the Gaussians are placed in
        rgb = model.canonical(pts.to(device), torch.zeros(len(pts), dtype=torch.long, device=device))[1].cpu()
    labels, _ = voxel_clusters(pts.numpy().astype(np.float64), c.n_gaussians, grid.lo, grid.voxel)
    wn = w.numpy().astype(np.float64)
    means = cluster_means(pts.numpy().astype(np.float64), labels, wn)
    colours = cluster_means(rgb.numpy().astype(np.float64), labels, wn)
    return {"means": means, "rgb": colours, "scale": knn_scale(means), "voxels": np.asarray(int(keep.sum())),
            "carved": np.asarray(n_carved), "interior": np.asarray(n_interior), "outside": np.asarray(n_outside)}


def template_gaussians(subject: PreparedSubject, frame: int, c: DistillConfig, seed: int) -> dict[str, np.ndarray]:
    """Gaussians sampled on the ground-truth body surface at the canonical frame (grey, kNN scales)."""
    verts = np.asarray(subject.gt("body_vertices")[frame], np.float64)
    faces = np.asarray(subject.gt("body_faces"), np.int64)
    means = sample_surface(verts, faces, c.template_gaussians, np.random.default_rng(seed))
    return {"means": means, "rgb": np.full((len(means), 3), _TEMPLATE_GREY), "scale": knn_scale(means)}


def write_gaussians(path: Path, g: dict[str, np.ndarray], opacity: float) -> None:
    """Isotropic, unrotated Gaussians as a standard 3DGS .ply (colour as the degree-0 SH coefficient)."""
    K = len(g["means"])
    rgb = np.clip(g["rgb"], 0.0, 1.0)
    write_ply(path, GaussianPly(
        means=g["means"],
        sh_dc=(rgb - 0.5) / _SH_C0,
        sh_rest=np.zeros((K, 0, 3)),
        opacity_logits=np.full(K, math.log(opacity / (1.0 - opacity))),
        log_scales=np.repeat(np.log(g["scale"])[:, None], 3, 1),
        quats=np.tile([1.0, 0.0, 0.0, 0.0], (K, 1)),
    ))


def pgi_metrics(subject: PreparedSubject, frame: int, pgi: np.ndarray, template: np.ndarray, radius: float,
                seed: int) -> dict[str, float]:
    """The PGI bar's figures at the canonical frame: garment coverage and clothed-surface precision."""
    body = (np.asarray(subject.gt("body_vertices")[frame]), np.asarray(subject.gt("body_faces"), np.int64))
    garment = (np.asarray(subject.gt("garment_vertices")[frame]), np.asarray(subject.gt("garment_faces"), np.int64))
    surface = dense_surface([body, garment], _SURFACE_SAMPLES, np.random.default_rng(seed))
    return {
        "coverage_gaussians": coverage(garment[0], pgi, radius),
        "coverage_template": coverage(garment[0], template, radius),
        "precision_gaussians": precision(pgi, surface, radius),
        "precision_template": precision(template, surface, radius),
    }


def _nerf_iou(nerf_dir: Path) -> float:
    path = nerf_dir / NERF_METRICS
    if not path.is_file():
        return float("nan")
    return float(json.loads(path.read_text()).get("silhouette_iou_mean", float("nan")))


def distil(cfg: SmagaConfig, model: NeRF4D, hull: Grid, hull_occ: torch.Tensor, meta: dict,
           subject: PreparedSubject, iou: float) -> tuple[dict, dict | None, dict]:
    """A trained 4D NeRF (and its checkpoint's provenance `meta`) -> the PGI Gaussians, the template Gaussians
    (None without gt/) and the summary that pgi_metrics.json holds (`iou`: the NeRF's silhouette IoU)."""
    c = cfg.distill
    frame = int(meta["frames"][0])  # the canonical frame: the first training frame
    warp = warp_of(subject, meta)
    views = load_views(subject, warp, list(meta["cameras"]))  # loaded once for the rays and the silhouettes
    rays = None
    if c.surface_band > 0 or c.carve_margin > 0:
        used = frame_samples(len(views), c.surface_frames)
        rays = ray_depths(model, warp, views, hull, hull_occ, used, c.surface_samples, c.carve_quantile)
    consistent = (partial(silhouette_consistent, warp=warp, views=views, fraction=c.silhouette_fraction,
                          dilate_px=c.silhouette_dilate_px, balance=c.silhouette_balance, bins=c.silhouette_bins)
                  if c.silhouette_fraction > 0 else None)
    pgi = distill_gaussians(model, hull, hull_occ, c, cfg.device, rays, consistent)
    template = template_gaussians(subject, frame, c, cfg.seed) if subject.has_gt() else None
    summary = {"n_gaussians": len(pgi["means"]), "surviving_voxels": int(pgi["voxels"]),
               "carved_voxels": int(pgi["carved"]), "interior_voxels": int(pgi["interior"]),
               "outside_voxels": int(pgi["outside"]),
               "canonical_frame": frame}
    if template is not None:
        summary |= pgi_metrics(subject, frame, pgi["means"], template["means"], c.eval_radius, cfg.seed)
        summary |= {"silhouette_iou": iou, "radius": c.eval_radius, "n_template": len(template["means"])}
        if rays is not None:  # where the NeRF's own surfaces lie along its training rays
            errors, garment = signed_depth_errors(rays, list(meta["frames"]), ClothedScene.of(subject))
            summary |= depth_metrics(errors, garment, c.eval_radius)
    return pgi, template, summary


def run(cfg: SmagaConfig) -> None:
    c = cfg.distill
    c.check()
    torch.manual_seed(cfg.seed)
    nerf_dir = cfg.paths.models("nerf4d", cfg.subject.name)
    model, hull, hull_occ, meta = load_checkpoint(nerf_dir / CHECKPOINT)
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    pgi, template, summary = distil(cfg, model, hull, hull_occ, meta, subject, _nerf_iou(nerf_dir))
    out = cfg.paths.canonical(subject.name)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_dir(out) as tmp:
        write_gaussians(tmp / "gaussians.ply", pgi, c.opacity)
        if template is not None:
            write_gaussians(tmp / "template.ply", template, c.opacity)
            (tmp / "pgi_metrics.json").write_text(json.dumps(summary, indent=1, allow_nan=True))
    parts = [f"{k} {v:.3f}" for k, v in summary.items() if isinstance(v, float) and math.isfinite(v)]
    print(f"distill: {subject.name}: {summary['n_gaussians']} Gaussians; " + ", ".join(parts))
