"""The graph file: `<root>/data/graph/<subject>/graph.npz`, written by `smaga graph`, read by `train-smad`.

    node_means [M,3]  node_colours_dc [M,3]  node_opacity_logit [M]  node_log_scales [M,3]  node_quats [M,4]
    senders [E]  receivers [E]  adjacency [E]  rest_offsets [E,3]  rho_a []  assignment [N]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smaga.errors import SmagaError
from smaga.graph.build import Gaussians, Graph
from smaga.io.atomic import atomic_file
from smaga.paths import PathsConfig

_NODE_FIELDS = ("means", "colours_dc", "opacity_logit", "log_scales", "quats")
_EDGE_FIELDS = ("senders", "receivers", "adjacency", "rest_offsets")


def graph_path(paths: PathsConfig, subject: str) -> Path:
    return paths.base / "data" / "graph" / subject / "graph.npz"


def save_graph(path: str | Path, graph: Graph) -> None:
    arrays = {f"node_{f}": getattr(graph.nodes, f) for f in _NODE_FIELDS}
    arrays.update({f: getattr(graph, f) for f in _EDGE_FIELDS})
    with atomic_file(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, rho_a=np.float64(graph.rho_a), assignment=graph.assignment, **arrays)


def load_graph(path: str | Path) -> Graph:
    """Read and validate a graph file; SmagaError names the file and what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise SmagaError(f"{path}: graph not found (run `smaga graph`)")
    try:
        with np.load(path) as z:
            nodes = Gaussians(**{f: z[f"node_{f}"] for f in _NODE_FIELDS})
            graph = Graph(nodes=nodes, rho_a=float(z["rho_a"]), assignment=z["assignment"],
                          **{f: z[f] for f in _EDGE_FIELDS})
    except (KeyError, AssertionError, ValueError) as err:
        raise SmagaError(f"{path}: bad graph file ({err})") from None
    M, E = len(graph.nodes), len(graph.senders)
    for name, arr, shape in (("receivers", graph.receivers, (E,)), ("adjacency", graph.adjacency, (E,)),
                             ("rest_offsets", graph.rest_offsets, (E, 3))):
        if arr.shape != shape:
            raise SmagaError(f"{path}: {name} shape {arr.shape} != {shape}")
    if E and (min(graph.senders.min(), graph.receivers.min()) < 0
              or max(graph.senders.max(), graph.receivers.max()) >= M):
        raise SmagaError(f"{path}: edge index out of range [0, {M})")
    return graph
