"""PGI: a trained 4D NeRF -> canonical Gaussians (distill's rules on the time-averaged density, then clustering),
the naked-template Gaussians, and the PGI bar's figures against the ground truth (docs/pgi.md, "Distillation").
`smaga distill` (smaga.distill.stage) writes what `distil` returns; the experiments call it on models in memory.
"""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING

import numpy as np
import torch

from smaga.distill.config import DistillConfig
from smaga.distill.depth import RayDepths, ray_depths, warp_of
from smaga.distill.depth_error import depth_metrics, signed_depth_errors
from smaga.distill.evidence import SilhouetteVotes, gather, select
from smaga.distill.grid import cluster_means, frame_samples, knn_scale, voxel_clusters
from smaga.distill.silhouette import silhouette_votes
from smaga.distill.surface import coverage, dense_surface, precision, sample_surface
from smaga.errors import SmagaError
from smaga.io.subject import Poses, PreparedSubject
from smaga.nerf4d import Grid, NeRF4D, SkeletonWarp, Views, load_views
from smaga.scene import ClothedScene
from smaga.template import BodyTemplate, read_template, template_file

if TYPE_CHECKING:
    from smaga.config import SmagaConfig

_TEMPLATE_GREY = 0.5  # the template carries no appearance; the LBS baseline learns its colours
_SURFACE_SAMPLES = 200_000  # per mesh, for distances to the ground-truth surface


def distill_gaussians(model: NeRF4D, hull: Grid, hull_occ: torch.Tensor, c: DistillConfig,
                      device: str = "cpu", rays: RayDepths | None = None,
                      silhouette: SilhouetteVotes | None = None) -> dict[str, np.ndarray]:
    """Canonical Gaussians of a trained model: means [K, 3], rgb [K, 3], scale [K] (isotropic, metres).

    rays: the training rays' termination points and depth maps; with c.surface_band > 0, thresholded voxels
    farther than the band from all the points are dropped, and with c.carve_margin > 0 those that enough views
    see through and, with c.hidden_fraction > 0, those hidden behind the surface in nearly every view
    (smaga.distill.carve).
    silhouette: canonical points [N, 3] -> the views' votes for them (smaga.distill.silhouette); voxels held by
    fewer than c.silhouette_fraction of the votes are dropped. None: no test.
    """
    ev = gather(model, hull, hull_occ, c, device, rays, silhouette)
    keep, n = select(ev, c)
    if not keep.any():
        raise SmagaError(
            f"distill: no voxel has time-averaged density above {c.threshold}/m (max {float(ev.density.max()):.1f}/m)"
            f" within {c.surface_band} m of a ray's termination point, not carved ({n['carved']} carved), not hidden"
            f" ({n['interior']} interior) and inside the silhouettes ({n['outside']} outside); lower"
            " distill.threshold, widen distill.surface_band, raise distill.carve_fraction or distill.hidden_fraction,"
            " lower distill.silhouette_fraction or train the 4D NeRF longer"
        )
    pts, w = ev.x[keep], ev.density[keep]
    with torch.no_grad():  # colour of the canonical frame (view 0): the pose the Gaussians are placed in
        rgb = model.canonical(pts.to(device), torch.zeros(len(pts), dtype=torch.long, device=device))[1].cpu()
    labels, means = clusters(pts.numpy().astype(np.float64), w.numpy().astype(np.float64), c.n_gaussians, ev.grid)
    colours = cluster_means(rgb.numpy().astype(np.float64), labels, w.numpy().astype(np.float64))
    return {"means": means, "rgb": colours, "scale": knn_scale(means), "voxels": np.asarray(int(keep.sum())),
            "carved": np.asarray(n["carved"]), "interior": np.asarray(n["interior"]),
            "outside": np.asarray(n["outside"])}


def clusters(pts: np.ndarray, density: np.ndarray, n: int, grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Kept voxel centres [M, 3] and their densities [M] -> cluster labels [M] and the density-weighted cluster
    means [K, 3], K <= n (voxel-grid clustering from the grid's own voxel side up)."""
    labels, _ = voxel_clusters(pts, n, grid.lo, grid.voxel)
    return labels, cluster_means(pts, labels, density)


def template_gaussians(body: BodyTemplate, poses: Poses, frame: int, c: DistillConfig,
                       seed: int) -> dict[str, np.ndarray]:
    """Gaussians sampled on the body template's surface posed at the canonical frame (grey, kNN scales)."""
    verts, faces = body.posed(poses, [frame])[0], body.faces
    means = sample_surface(verts, faces, c.template_gaussians, np.random.default_rng(seed))
    return {"means": means, "rgb": np.full((len(means), 3), _TEMPLATE_GREY), "scale": knn_scale(means)}


def clothed_surface(subject: PreparedSubject, frame: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The ground truth the PGI bar is measured against at `frame`: the garment's vertices [n, 3] and a dense
    point stand-in [M, 3] for the clothed surface (body plus garment)."""
    body = (np.asarray(subject.gt("body_vertices")[frame]), np.asarray(subject.gt("body_faces"), np.int64))
    garment = (np.asarray(subject.gt("garment_vertices")[frame]), np.asarray(subject.gt("garment_faces"), np.int64))
    return garment[0], dense_surface([body, garment], _SURFACE_SAMPLES, np.random.default_rng(seed))


def pgi_metrics(subject: PreparedSubject, frame: int, pgi: np.ndarray, template: np.ndarray, radius: float,
                seed: int) -> dict[str, float]:
    """The PGI bar's figures at the canonical frame: garment coverage and clothed-surface precision."""
    garment, surface = clothed_surface(subject, frame, seed)
    return {
        "coverage_gaussians": coverage(garment, pgi, radius),
        "coverage_template": coverage(garment, template, radius),
        "precision_gaussians": precision(pgi, surface, radius),
        "precision_template": precision(template, surface, radius),
    }


def training_rays(c: DistillConfig, model: NeRF4D, warp: SkeletonWarp, views: Views, hull: Grid,
                  hull_occ: torch.Tensor) -> RayDepths | None:
    """The surface_frames views' termination points and depth maps, or None when neither the band nor carving
    needs them."""
    if c.surface_band <= 0 and c.carve_margin <= 0:
        return None
    used = frame_samples(len(views), c.surface_frames)
    return ray_depths(model, warp, views, hull, hull_occ, used, c.surface_samples, c.carve_quantile)


def silhouette_of(c: DistillConfig, warp: SkeletonWarp, views: Views) -> SilhouetteVotes:
    """The silhouette test's votes at c's dilation and heading balance."""
    return partial(silhouette_votes, warp=warp, views=views, dilate_px=c.silhouette_dilate_px,
                   balance=c.silhouette_balance, bins=c.silhouette_bins)


def distil(cfg: SmagaConfig, model: NeRF4D, hull: Grid, hull_occ: torch.Tensor, meta: dict,
           subject: PreparedSubject, iou: float) -> tuple[dict, dict, dict]:
    """A trained 4D NeRF (and its checkpoint's provenance `meta`) -> the PGI Gaussians, the template Gaussians
    (on `smaga template`'s body) and the summary that pgi_metrics.json holds (`iou`: the NeRF's silhouette IoU)."""
    c = cfg.distill
    frame = int(meta["frames"][0])  # the canonical frame: the first training frame
    warp = warp_of(subject, meta)
    views = load_views(subject, warp, list(meta["cameras"]))  # loaded once for the rays and the silhouettes
    rays = training_rays(c, model, warp, views, hull, hull_occ)
    pgi = distill_gaussians(model, hull, hull_occ, c, cfg.device, rays,
                            silhouette_of(c, warp, views) if c.silhouette_fraction > 0 else None)
    poses = subject.poses()
    body = read_template(template_file(cfg.paths.template(cfg.subject.name)), len(poses.joint_names))
    template = template_gaussians(body, poses, frame, c, cfg.seed)
    summary = {"n_gaussians": len(pgi["means"]), "surviving_voxels": int(pgi["voxels"]),
               "carved_voxels": int(pgi["carved"]), "interior_voxels": int(pgi["interior"]),
               "outside_voxels": int(pgi["outside"]),
               "canonical_frame": frame, "ground_truth": subject.has_gt()}
    if subject.has_gt():  # scoring only: the Gaussians above never saw gt/
        summary |= pgi_metrics(subject, frame, pgi["means"], template["means"], c.eval_radius, cfg.seed)
        summary |= {"silhouette_iou": iou, "radius": c.eval_radius, "n_template": len(template["means"])}
        if rays is not None:  # where the NeRF's own surfaces lie along its training rays
            errors, garment = signed_depth_errors(rays, list(meta["frames"]), ClothedScene.of(subject))
            summary |= depth_metrics(errors, garment, c.eval_radius)
    return pgi, template, summary


