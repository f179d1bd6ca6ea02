"""`smaga ablate ablations.row=<name>`: one ablation row = graph + train-smad + evaluate under the row's config.

Reads  <root>/data/prepared/<subject>/            (synth / extract)
       <root>/data/canonical/<subject>/gaussians.ply   (distill, the PGI output)
Writes <root>/data/ablations/<subject>/<row>/     the row's own workspace, one DVC output per row:
         data/graph/<subject>/graph.npz              the row's graph (table C rows change its node count)
         models/ablate_<row>/<subject>/              SMAD model and checkpoint
         reports/stages/ablate_<row>/<subject>/      train-smad's summary.json and DVCLive log (and graph's)
         data/renders/<subject>/ablate_<row>/        renders of every split
         reports/metrics/<subject>/ablate_<row>.json {split: {metric: value}, "protocol": {...}}
         row.json                                    the row's overrides, node count, iterations, seconds
       <root>/reports/ablation-metrics/<subject>/<row>.json   the row's metrics by split (a DVC metrics file:
                                                   it may not lie inside the workspace, another DVC output)

Why a workspace per row: the graph stage writes one graph per subject, and the node-count rows need their own.
Running the unchanged graph / train-smad / evaluate stages with `paths.root` pointed at the row's folder (the
shared inputs linked in for the run, unlinked before the folder is published) keeps every row isolated and
cached on its own, and runs exactly the code the main pipeline runs.

The workspace is built in `.<row>.work-resume/` beside it and renamed into place once complete. That folder is
kept when a run is killed, so a rerun of the same command (a resubmitted or requeued job, `dvc repro`) finds
train-smad's resume state in it and continues from the last checkpoint instead of starting over.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path

from omegaconf import OmegaConf

from smaga.ablations.rows import method_name, row_config, row_overrides
from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.atomic import atomic_file
from smaga.io.lock import exclusive
from smaga.io.publish import publication, recover
from smaga.paths import PathsConfig
from smaga.stages import run_stage

ROW_STAGES = ("graph", "train-smad", "evaluate")


def workspace(cfg: SmagaConfig, row: str) -> Path:
    """The folder a row writes (its DVC output)."""
    return cfg.paths.base / "data" / "ablations" / cfg.subject.name / row


def row_metrics(cfg: SmagaConfig, row: str) -> Path:
    """The metrics JSON of a row inside its workspace."""
    return workspace(cfg, row) / "reports" / "metrics" / cfg.subject.name / f"{method_name(row)}.json"


def row_summary(cfg: SmagaConfig, row: str) -> Path:
    """train-smad's summary.json (node count, iterations) of a row inside its workspace."""
    paths = PathsConfig(root=str(workspace(cfg, row)))
    return paths.stage_report(method_name(row), cfg.subject.name) / "summary.json"


def metrics_dir(cfg: SmagaConfig) -> Path:
    """The DVC metrics of the study (each row's, the verdicts): outside every DVC output folder, and outside
    reports/metrics/<subject>, which the main pipeline's report stage depends on."""
    return cfg.paths.base / "reports" / "ablation-metrics" / cfg.subject.name


def metrics_file(cfg: SmagaConfig, row: str) -> Path:
    """The row's metrics by split, for `dvc metrics show`."""
    return metrics_dir(cfg) / f"{row}.json"


def resume_dir(cfg: SmagaConfig, row: str) -> Path:
    """Where a row is built, kept across a kill (the `.*.work-*` name that .gitignore skips)."""
    path = workspace(cfg, row)
    return path.with_name(f".{path.name}.work-resume")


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
        if link.is_symlink():  # left by a killed run of this row
            link.unlink()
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


def _headline(metrics: Path) -> dict:
    """{split: {metric: number}} of a row's metrics JSON: what `dvc metrics show` lists."""
    doc = json.loads(metrics.read_text())
    return {split: {k: v for k, v in values.items() if isinstance(v, (int, float))}
            for split, values in doc.items() if split != "protocol" and isinstance(values, dict)}


def _build(cfg: SmagaConfig, name: str, work: Path) -> None:
    """Run the row's stages in `work` (resuming what a killed run left there), then write its row.json."""
    rcfg = row_config(cfg, name)
    wcfg = dataclasses.replace(rcfg, paths=PathsConfig(root=str(work)),
                               evaluate=dataclasses.replace(rcfg.evaluate, methods=[method_name(name)]))
    links = _link_inputs(work, cfg, _inputs(cfg))
    seconds: dict[str, float] = {}
    try:
        for verb in ROW_STAGES:
            start = time.perf_counter()
            run_stage(verb, wcfg)
            seconds[verb] = round(time.perf_counter() - start, 1)
    finally:
        _unlink(links, work)
    summary = {
        "row": name, "method": method_name(name), "about": cfg.ablations.rows[name].about,
        "overrides": row_overrides(cfg, name), "graph_nodes": rcfg.graph.n_nodes,
        "iterations": rcfg.smad.train.iterations, "seconds": seconds,
        "smad": OmegaConf.to_container(OmegaConf.structured(rcfg.smad)),
    }
    (work / "row.json").write_text(json.dumps(summary, indent=1) + "\n")


def run(cfg: SmagaConfig) -> None:
    name = cfg.ablations.row
    if not name:
        known = ", ".join(cfg.ablations.rows) or "none"
        raise SmagaError(f"ablations.row: empty; name the row to run, e.g. ablations.row=A0 (rows: {known})")
    row_config(cfg, name)  # a bad row fails before anything is written
    _inputs(cfg)
    path, work = workspace(cfg, name), resume_dir(cfg, name)
    with exclusive(path, "ablate"):
        recover(path, [path])  # a killed run's publication: rolled forward, or its staged folder deleted
        if work.is_dir():
            print(f"smaga ablate: row {name} resumes from {work}", file=sys.stderr)
        work.mkdir(parents=True, exist_ok=True)
        _build(cfg, name, work)
        metrics = work / row_metrics(cfg, name).relative_to(path)
        with atomic_file(metrics_file(cfg, name)) as tmp:
            tmp.write_text(json.dumps(_headline(metrics), indent=1) + "\n")
        with publication(path, [path]) as (staged,):
            staged.rmdir()
            work.rename(staged)  # the finished row replaces the old one at the commit
