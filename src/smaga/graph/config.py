"""Schema of the `graph` stage (conf/graph/default.yaml; the profiles scale `n_nodes`)."""

from __future__ import annotations

from dataclasses import dataclass

from smaga.errors import SmagaError


@dataclass
class GraphConfig:
    """Voxel downsampling of the canonical Gaussians to M nodes and the kNN graph over them (paper Sec. 2)."""

    n_nodes: int = 8000  # M: target node count; the voxel size is searched so that M' <= M nodes survive (C rows)
    k: int = 6  # neighbours per node of the kNN graph
    symmetric: bool = True  # add j->i for every i->j, so A is symmetric and springs act both ways
    rho_a_scale: float = 1.0  # rho_a = rho_a_scale * median kNN edge length (scale-free across M)

    def check(self) -> None:
        """Raise SmagaError naming the field when a value is outside its domain (the stage would fail after
        reading the canonical Gaussians, or build a graph without edges)."""
        if self.n_nodes < 2:
            raise SmagaError(f"graph.n_nodes: {self.n_nodes} < 2 (a graph needs two nodes for an edge)")
        if self.k < 1:
            raise SmagaError(f"graph.k: {self.k} < 1 (neighbours per node)")
        if not self.rho_a_scale > 0:
            raise SmagaError(f"graph.rho_a_scale: {self.rho_a_scale} is not a scale > 0 of the median edge length")
