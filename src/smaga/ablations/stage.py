"""`smaga ablate ablations.row=<name>`: one ablation row = graph + train-smad + evaluate under the row's config.

Reads  <root>/data/prepared/<subject>/            (synth / extract)
       <root>/data/canonical/<subject>/gaussians.ply   (distill, the PGI output)
Writes <root>/data/ablations/<subject>/<row>/     the row's own workspace, one DVC output per row:
         data/graph/<subject>/graph.npz              the row's graph (table C rows change its node count)
         models/ablate_<row>/<subject>/              SMAD checkpoint, summary.json, DVCLive log
         data/renders/<subject>/ablate_<row>/        renders of every split
         reports/metrics/<subject>/ablate_<row>.json {split: {metric: value}, "protocol": {...}}
         row.json                                    the row's overrides, node count, iterations, seconds

Why a workspace per row: the graph stage writes one graph per subject, and the node-count rows need their own.
Running the unchanged graph / train-smad / evaluate stages with `paths.root` pointed at the row's folder (the
shared inputs linked in for the run, unlinked before the folder is published) keeps every row isolated and
cached on its own, and runs exactly the code the main pipeline runs.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

from omegaconf import OmegaConf

from smaga.ablations.rows import method_name, row_config, row_overrides
from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.atomic import atomic_dir
from smaga.paths import PathsConfig
from smaga.stages import run_stage

ROW_STAGES = ("graph", "train-smad", "evaluate")


def workspace(cfg: SmagaConfig, row: str) -> Path:
    """The folder a row writes (its DVC output)."""
    return cfg.paths.base / "data" / "ablations" / cfg.subject.name / row


def row_metrics(cfg: SmagaConfig, row: str) -> Path:
    """The metrics JSON of a row inside its workspace."""
    return workspace(cfg, row) / "reports" / "metrics" / cfg.subject.name / f"{method_name(row)}.json"


def _inputs(cfg: SmagaConfig) -> dict[str, Path]:
    subject = cfg.subject.name
    prepared, canonical = cfg.paths.prepared(subject), cfg.paths.canonical(subject)
    if not (prepared / "splits.json").is_file():
        raise SmagaError(f"{prepared}: no prepared subject (run `smaga synth` or `smaga extract`)")
    if not (canonical / "gaussians.ply").is_file():
        raise SmagaError(f"{canonical / 'gaussians.ply'}: canonical Gaussians not found (run `smaga distill`)")
    return {"prepared": prepared, "canonical": canonical}


def _link_inputs(root: Path, cfg: SmagaConfig, inputs: dict[str, Path]) -> list[Path]:
    """Symlink the shared inputs into a row workspace; returns the links (removed before publishing)."""
    paths = PathsConfig(root=str(root))
    links = []
    for kind, src in inputs.items():
        link = getattr(paths, kind)(cfg.subject.name)
        link.parent.mkdir(parents=True, exist_ok=True)
        link.symlink_to(src.resolve(), target_is_directory=True)
        links.append(link)
    return links


def _unlink(links: list[Path], root: Path) -> None:
    for link in links:
        if link.is_symlink():
            link.unlink()
        # data/prepared/ and data/canonical/ held nothing but the link
        parent = link.parent
        if parent != root and parent.is_dir() and not any(parent.iterdir()):
            parent.rmdir()


def run(cfg: SmagaConfig) -> None:
    name = cfg.ablations.row
    if not name:
        known = ", ".join(cfg.ablations.rows) or "none"
        raise SmagaError(f"ablations.row: empty; name the row to run, e.g. ablations.row=A0 (rows: {known})")
    rcfg = row_config(cfg, name)
    inputs = _inputs(cfg)
    method = method_name(name)
    seconds: dict[str, float] = {}
    with atomic_dir(workspace(cfg, name)) as tmp:
        wcfg = dataclasses.replace(rcfg, paths=PathsConfig(root=str(tmp)),
                                   evaluate=dataclasses.replace(rcfg.evaluate, methods=[method]))
        links = _link_inputs(tmp, cfg, inputs)
        try:
            for verb in ROW_STAGES:
                start = time.perf_counter()
                run_stage(verb, wcfg)
                seconds[verb] = round(time.perf_counter() - start, 1)
        finally:
            _unlink(links, tmp)
        summary = {
            "row": name, "method": method, "about": cfg.ablations.rows[name].about,
            "overrides": row_overrides(cfg, name), "graph_nodes": rcfg.graph.n_nodes,
            "iterations": rcfg.smad.train.iterations, "seconds": seconds,
            "smad": OmegaConf.to_container(OmegaConf.structured(rcfg.smad)),
        }
        (tmp / "row.json").write_text(json.dumps(summary, indent=1) + "\n")
