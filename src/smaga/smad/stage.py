"""`smaga train-smad`: train the SMAD deformer of a subject, then render every split from its rest start.

Reads  <root>/data/prepared/<subject>/ and <root>/data/graph/<subject>/graph.npz
Writes <root>/models/<method>/<subject>/{model.pt, checkpoint.pt, summary.json, live/}
       <root>/data/renders/<subject>/<method>/<split>/...   (smaga.smad.splits)
"""

from __future__ import annotations

import hashlib
import json
import resource
import time
from pathlib import Path
import numpy as np
import torch
from omegaconf import OmegaConf

from smaga.config import SmagaConfig
from smaga.graph import graph_path, load_graph
from smaga.io.atomic import atomic_file, write_text
from smaga.io.digest import content_digest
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
    # a file object: torch names the zip's inner folder "archive", not after the temporary file (its name
    # holds the PID), so the bytes repeat run to run and `dvc repro` reproduces them
    with atomic_file(path) as tmp, open(tmp, "wb") as f:
        torch.save({"model": sim.state_dict(), "stats": sim.stats.as_dict(),
                    "smad": OmegaConf.to_container(OmegaConf.structured(cfg.smad))}, f)


def run(cfg: SmagaConfig) -> None:
    start = time.perf_counter()
    cfg.smad.check()  # again: a config built in code (dataclasses.replace, the tests) skips validate
    name, device = cfg.subject.name, cfg.device
    subject = PreparedSubject(cfg.paths.prepared(name))
    gpath = graph_path(cfg.paths, name)
    graph = load_graph(gpath)
    clips = train_clips(subject, device)
    sim = build_model(cfg.smad, graph, subject, [c.clip for c in clips], cfg.seed, device)
    model_dir = cfg.paths.models(cfg.smad.method, name)
    model_dir.mkdir(parents=True, exist_ok=True)
    fp = fingerprint(cfg, [gpath, subject.root])
    trainer = Trainer(cfg.smad, sim, clips, cfg.seed, cfg.render, fp)
    history = fit(trainer, model_dir / "checkpoint.pt", model_dir / "live")
    save_model(model_dir / "model.pt", sim, cfg)
    train_s = time.perf_counter() - start
    counts = render_splits(sim, subject, cfg.paths.renders(cfg.smad.method, name), cfg.render, device)
    tail = history[-50:]
    summary = {
        "iterations": trainer.iteration, "warmup_iterations": trainer.warmup, "nodes": sim.n_nodes, "edges": int(len(graph.senders)),
        "train_seconds": round(train_s, 1), "total_seconds": round(time.perf_counter() - start, 1),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "rendered_frames": counts,
        "final_losses": {k: float(np.mean([h[k] for h in tail if k in h])) for k in (tail[-1] if tail else {})},
    }
    write_text(model_dir / "summary.json", json.dumps(summary, indent=1))
