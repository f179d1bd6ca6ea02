"""`smaga train-smad`: train the SMAD deformer of a subject, then render every split from its rest start.

Reads  <root>/data/prepared/<subject>/ and <root>/data/graph/<subject>/graph.npz
Writes <root>/models/<method>/<subject>/{model.pt, checkpoint.pt}          (DVC's cache)
       <root>/data/renders/<subject>/<method>/<split>/...   (smaga.smad.splits)
       <root>/reports/stages/<method>/<subject>/{summary.json, dvclive/}  (git: metrics and training curves)
all published in one step after training and rendering (smaga.io.outputs); the resume state of an unfinished
run (checkpoint and log) lives in <root>/models/<method>/.<subject>.work-<fingerprint>/.
"""

from __future__ import annotations

import hashlib
import json
import resource
import shutil
import time
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from smaga.config import SmagaConfig
from smaga.graph import graph_path, load_graph
from smaga.io.digest import content_digest
from smaga.io.outputs import CHECKPOINT, LOG, STATE, StageOutputs, save_torch, stage_outputs
from smaga.io.subject import PreparedSubject
from smaga.smad.data import build_model
from smaga.smad.simulator import Smad
from smaga.smad.splits import render_splits
from smaga.smad.train import Trainer, fit, train_clips


def fingerprint(cfg: SmagaConfig, inputs: list[Path]) -> str:
    """Identity of a training run: the SMAD and renderer settings, the seed and the content of its inputs (the
    prepared subject, the graph): checkpoints must match. The renderer is in the loss, so a checkpoint trained
    through another one is not resumed."""
    smad = OmegaConf.to_yaml(OmegaConf.structured(cfg.smad))
    render = OmegaConf.to_yaml(OmegaConf.structured(cfg.render))
    return hashlib.sha256(f"{smad}|{render}|{cfg.seed}|{content_digest(*inputs)}".encode()).hexdigest()[:16]


def save_model(path: Path, sim: Smad, cfg: SmagaConfig) -> None:
    # the bytes repeat run to run, resumed or not, so `dvc repro` reproduces them
    save_torch(path, {"model": sim.state_dict(), "stats": sim.stats.as_dict(),
                      "smad": OmegaConf.to_container(OmegaConf.structured(cfg.smad))})


def run(cfg: SmagaConfig) -> None:
    cfg.smad.check()  # again: a config built in code (dataclasses.replace, the tests) skips validate
    method, name = cfg.smad.method, cfg.subject.name
    report = cfg.paths.stage_report(method, name)
    report.parent.mkdir(parents=True, exist_ok=True)
    with stage_outputs("train-smad", cfg.paths.models(method, name), cfg.paths.renders(method, name),
                       report) as outs:
        _train_and_render(cfg, outs)


def _train_and_render(cfg: SmagaConfig, outs: StageOutputs) -> None:
    """Train from the run's resume folder, then write every output into staged folders published together."""
    start = time.perf_counter()
    name, device = cfg.subject.name, cfg.device
    subject = PreparedSubject(cfg.paths.prepared(name))
    gpath = graph_path(cfg.paths, name)
    graph = load_graph(gpath)
    clips = train_clips(subject, device)
    sim = build_model(cfg.smad, graph, subject, [c.clip for c in clips], cfg.seed, device)
    fp = fingerprint(cfg, [gpath, subject.root])
    work = outs.work(fp)
    trainer = Trainer(cfg.smad, sim, clips, cfg.seed, cfg.render, fp)
    fit(trainer, work, work / LOG)
    train_s = time.perf_counter() - start
    with outs.publish() as (model_dir, renders, report):
        save_model(model_dir / "model.pt", sim, cfg)
        shutil.copyfile(work / STATE / CHECKPOINT, model_dir / CHECKPOINT)
        shutil.copytree(work / LOG, report / LOG)
        counts = render_splits(sim, subject, renders, cfg.render, device)
        tail = trainer.recent  # in the checkpoint: a resumed run averages what the uninterrupted one would
        summary = {
            "iterations": trainer.iteration, "warmup_iterations": trainer.warmup, "nodes": sim.n_nodes,
            "edges": int(len(graph.senders)),
            "train_seconds": round(train_s, 1), "total_seconds": round(time.perf_counter() - start, 1),
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
            "rendered_frames": counts,
            "final_losses": {k: float(np.mean([h[k] for h in tail if k in h])) for k in (tail[-1] if tail else {})},
        }
        (report / "summary.json").write_text(json.dumps(summary, indent=1))
