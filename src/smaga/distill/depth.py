"""Where the 4D NeRF's training rays terminate, in canonical space: the surface the images actually saw.

Each training ray's median-weight sample (half of its alpha in front of it) is its termination point; its
canonical position (skeleton warp + learned residual, the very map the NeRF was trained through) is kept for
rays whose alpha exceeds one half. Thresholded voxels far from every such point are matter no training view
ever stopped at: floaters in the loose hull, the inside of a fuzzy solid. See docs/pgi.md ("Distillation").
"""

from __future__ import annotations

import numpy as np
import torch

from smaga.io.subject import PreparedSubject
from smaga.nerf4d.hull import Grid
from smaga.nerf4d.model import NeRF4D, render_rays
from smaga.nerf4d.train import Views, gather_rays, load_views, view_ranges
from smaga.nerf4d.warp import SkeletonWarp


def warp_of(subject: PreparedSubject, meta: dict) -> SkeletonWarp:
    """The skeleton warp a 4D NeRF checkpoint was trained with (its provenance `meta`)."""
    skirt = meta.get("skin_skirt", (0.0, 0.0))
    return SkeletonWarp(subject.poses(), list(meta["frames"]), int(meta["skin_k"]), float(meta["skin_sigma"]),
                        (float(skirt[0]), float(skirt[1])))


@torch.no_grad()
def termination_points(model: NeRF4D, subject: PreparedSubject, meta: dict, hull: Grid, hull_occ: torch.Tensor,
                       views_used: torch.Tensor, samples: int, chunk: int = 16384) -> np.ndarray:
    """Canonical termination points [P, 3] of every hull-covered pixel with alpha > 0.5 in the given views.

    Args:
        views_used: [K] indices into the checkpoint's (camera, frame) training views.
        samples: mid-point samples per ray between the hull's near and far depth.
    """
    assert views_used.ndim == 1, f"views_used {tuple(views_used.shape)} != [K]"
    warp = warp_of(subject, meta)
    allv = load_views(subject, warp, list(meta["cameras"]))
    sel = views_used.tolist()
    views = Views([allv.cams[v] for v in sel], allv.times[sel], allv.rgb[sel], allv.mask[sel], allv.origins[sel],
                  allv.dirs[sel])
    near, far = view_ranges(warp, views, hull, hull_occ)
    out = []
    for v in range(len(views)):
        pix = torch.nonzero(near[v] < far[v]).flatten()
        for s in range(0, len(pix), chunk):
            p = pix[s : s + chunk][None]
            o, d, n, f, _, _ = gather_rays(views, torch.tensor([v]), p, near, far)
            r = render_rays(model, warp, hull, hull_occ, o, d, n, f, views.times[v : v + 1], samples,
                            with_colour=False, with_surface=True)
            out.append(r["surface"][0][r["alpha"][0] > 0.5])
    return torch.cat(out).numpy() if out else np.zeros((0, 3), np.float32)
