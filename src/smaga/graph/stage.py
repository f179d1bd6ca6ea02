"""`smaga graph`: canonical Gaussians (.ply) -> the Gaussian graph (docs/smad.md, "The graph").

Reads  <root>/data/canonical/<subject>/gaussians.ply   (the PGI output)
Writes <root>/data/graph/<subject>/graph.npz            (smaga.graph.io)
       <root>/reports/stages/graph/<subject>/summary.json (counts, rho_a, median edge length, the stage's time)
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.graph.build import Gaussians, build_graph
from smaga.graph.io import graph_path, save_graph
from smaga.io.outputs import write_summary


def read_canonical(path: Path) -> Gaussians:
    """The canonical Gaussians of a .ply file (3DGS fields); SmagaError when missing or empty."""
    from smaga.io.ply import read_ply

    if not path.is_file():
        raise SmagaError(f"{path}: canonical Gaussians not found (run the PGI stage `smaga distill`)")
    g = read_ply(path)
    out = Gaussians(means=np.asarray(g.means, np.float64), colours_dc=np.asarray(g.sh_dc, np.float32),
                    opacity_logit=np.asarray(g.opacity_logits, np.float32),
                    log_scales=np.asarray(g.log_scales, np.float32), quats=np.asarray(g.quats, np.float32))
    if len(out) == 0:
        raise SmagaError(f"{path}: no Gaussians")
    for field in ("means", "colours_dc", "opacity_logit", "log_scales", "quats"):
        if not np.isfinite(getattr(out, field)).all():
            raise SmagaError(f"{path}: non-finite Gaussian {field}")
    return out


def run(cfg: SmagaConfig) -> None:
    start = time.perf_counter()
    g = cfg.graph
    g.check()  # again: a config built in code (dataclasses.replace, the tests) skips validate
    src = cfg.paths.canonical(cfg.subject.name) / "gaussians.ply"
    graph = build_graph(read_canonical(src), g.n_nodes, g.k, g.symmetric, g.rho_a_scale)
    dest = graph_path(cfg.paths, cfg.subject.name)
    save_graph(dest, graph)
    summary = {"gaussians": int(len(graph.assignment)), "nodes": len(graph.nodes), "edges": int(len(graph.senders)),
               "rho_a": graph.rho_a, "median_edge": float(np.median(graph.rest_lengths)), "k": g.k,
               "seconds": round(time.perf_counter() - start, 1)}
    write_summary(cfg.paths.stage_report("graph", cfg.subject.name), summary)
