"""The `distill` stage (PGI): time-averaged 4D NeRF density -> distill's rules -> clustered canonical Gaussians.

The public API, what other packages may import (`from smaga.distill import ...`; docs/pgi.md, "Distillation"):

- `distil`: a trained 4D NeRF (in memory) -> the PGI Gaussians, the template Gaussians and pgi_metrics.json's
  summary, exactly as `smaga distill` computes them;
- its parts, for the experiments that sweep the rules: `warp_of` (a checkpoint's skeleton warp), `training_rays`
  (`RayDepths`), `silhouette_of`, `gather` and `select` (the rules' inputs, gathered once, and the rules),
  `clusters`, `clothed_surface`, `coverage`, `precision`.

Every name is imported on first access, so `smaga.config` (which imports `smaga.distill.config`) never imports
torch through this package.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.distill.depth import RayDepths, warp_of
    from smaga.distill.evidence import Evidence, gather, select
    from smaga.distill.gaussians import clothed_surface, clusters, distil, silhouette_of, training_rays
    from smaga.distill.surface import coverage, precision

__all__, __getattr__ = lazy_exports(__name__, {
    "depth": ("RayDepths", "warp_of"),
    "evidence": ("Evidence", "gather", "select"),
    "gaussians": ("clothed_surface", "clusters", "distil", "silhouette_of", "training_rays"),
    "surface": ("coverage", "precision"),
})
