"""The velocity-encoded Gaussian graph: voxel-downsampled canonical Gaussians, kNN edges, A_ij, rest offsets.

The public API: `Graph` (and the `Gaussians` it merges), `build_graph`, and the graph file of a subject,
`load_graph(graph_path(cfg.paths, subject))` (written by `smaga graph`), and `read_canonical` of PGI's .ply.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.graph.build import Gaussians, Graph, build_graph
    from smaga.graph.io import graph_path, load_graph, save_graph
    from smaga.graph.stage import read_canonical

__all__, __getattr__ = lazy_exports(__name__, {
    "build": ("Gaussians", "Graph", "build_graph"),
    "io": ("graph_path", "load_graph", "save_graph"),
    "stage": ("read_canonical",),
})
