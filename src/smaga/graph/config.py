"""Schema of the `graph` stage (conf/graph/default.yaml; the profiles scale `n_nodes`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class GraphConfig:
    """Voxel downsampling of the canonical Gaussians to M nodes and the kNN graph over them (paper Sec. 2)."""

    n_nodes: int = 8000  # M: target node count; the voxel size is searched so that M' <= M nodes survive (C rows)
    k: int = 6  # neighbours per node of the kNN graph
    symmetric: bool = True  # add j->i for every i->j, so A is symmetric and springs act both ways
    rho_a_scale: float = 1.0  # rho_a = rho_a_scale * median kNN edge length (scale-free across M)
