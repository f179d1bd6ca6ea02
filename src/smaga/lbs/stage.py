"""`smaga train-lbs`: train the LBS baseline on the train split, then render every requested split.

Reads  <root>/data/prepared/<subject>/ (frames, cameras, poses.npz, splits.json; never gt/)
       <root>/data/template/<subject>/template.npz (the body template of `smaga template`)
Writes <root>/models/lbs/<subject>/checkpoint.pt        the final checkpoint (DVC's cache)
       <root>/data/renders/<subject>/lbs/<split>/...   renders and centres.npy for `evaluate`
       <root>/reports/stages/lbs/<subject>/           summary.json and dvclive/ (git: metrics, training curves)
all published in one step after training and rendering (smaga.io.outputs); the resume state of an unfinished
run (checkpoint and log) lives in <root>/models/lbs/.<subject>.work-<fingerprint>/.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf

from smaga.config import SmagaConfig
from smaga.io.digest import content_digest
from smaga.io.outputs import CHECKPOINT, LOG, STATE, StageOutputs, restore_log, stage_outputs
from smaga.io.subject import PreparedSubject, present_splits
from smaga.template import template_file
from smaga.lbs import densify
from smaga.lbs.data import TrainViews, canonical_frame, train_views
from smaga.lbs.model import LbsAvatar
from smaga.lbs.renders import render_split
from smaga.lbs.template import load_template
from smaga.lbs.train import FingerprintMismatch, TrainState, build_optimizer, load_checkpoint, train

METHOD = "lbs"


def fingerprint(cfg: SmagaConfig, subject_root: Path, template: Path) -> str:
    """Hash of everything that changes the trained model (not logging, resume or which splits render): the
    settings, the seed and the content of the prepared subject and of the body template."""
    lbs = OmegaConf.to_container(OmegaConf.structured(cfg.lbs))
    assert isinstance(lbs, dict)
    for key in ("resume", "render_splits"):
        lbs.pop(key)
    for key in ("checkpoint_every", "log_every"):
        lbs["train"].pop(key)
    render = OmegaConf.to_container(OmegaConf.structured(cfg.render))
    doc = {"lbs": lbs, "render": render, "seed": cfg.seed, "subject": cfg.subject.name, "threads": cfg.threads,
           "device": cfg.device, "inputs": content_digest(subject_root, template)}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def run(cfg: SmagaConfig) -> None:
    cfg.lbs.check()
    name = cfg.subject.name
    report = cfg.paths.stage_report(METHOD, name)
    report.parent.mkdir(parents=True, exist_ok=True)
    with stage_outputs("train-lbs", cfg.paths.models(METHOD, name), cfg.paths.renders(METHOD, name),
                       report) as outs:
        _train_and_render(cfg, outs)


def _train_and_render(cfg: SmagaConfig, outs: StageOutputs) -> None:
    """Train from the run's resume folder, then write every output into staged folders published together."""
    device = torch.device(cfg.device)
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    canonical = canonical_frame(subject, cfg.lbs.canonical_frame)
    template_path = template_file(cfg.paths.template(cfg.subject.name))
    template = load_template(template_path, subject.poses(), canonical)
    torch.manual_seed(cfg.seed)  # network initialisation
    model = LbsAvatar(cfg.lbs, template, np.random.default_rng(cfg.seed)).to(device)
    data = train_views(subject, subject.splits()["train"], canonical).to(device)
    rendered, absent = present_splits(subject, cfg.lbs.render_splits, "lbs.render_splits")
    rcfg = cfg.render

    fp = fingerprint(cfg, subject.root, template_path)
    work = outs.work(fp)
    start = time.perf_counter()
    state, resumed = _train(cfg, model, data, work, fp)
    train_s = time.perf_counter() - start

    model.eval()
    start = time.perf_counter()
    scores = {}
    with outs.publish() as (model_dir, renders, report):
        for name in rendered:
            (renders / name).mkdir()
            scores[name] = render_split(model, subject, name, canonical, renders / name, rcfg, device)
        shutil.copyfile(work / STATE / CHECKPOINT, model_dir / CHECKPOINT)
        shutil.copytree(work / LOG, report / LOG)
        summary = {
            "method": METHOD, "subject": cfg.subject.name, "iterations": state.iteration,
            "gaussians": model.n_gaussians, "resumed_from_checkpoint": resumed, "train_seconds": train_s,
            "render_seconds": time.perf_counter() - start, "l1_history": state.history,
            "psnr_lbs_internal": {k: v["psnr"] for k, v in scores.items()}, "splits_absent": absent,
        }  # fmt: skip
        (report / "summary.json").write_text(json.dumps(summary, indent=1))
    for name, s in scores.items():
        print(f"train-lbs: {name}: PSNR {s['psnr']:.2f} dB over {s['images']} images", file=sys.stderr)


def _train(cfg: SmagaConfig, model: LbsAvatar, data: TrainViews, work: Path, fp: str) -> tuple[TrainState, bool]:
    """Train from the run's resume state in `work` (or from scratch), logging into it; returns whether it resumed."""
    from dvclive import Live

    state, opt, resumed = _start(cfg, model, work, fp)
    # dvc.yaml declares the log's metrics and plots in this stage's entry (see smaga.smad.train.fit)
    with Live(dir=str(work / LOG), dvcyaml=False, save_dvc_exp=False, resume=resumed) as live:
        state = train(model, data, cfg.lbs, work, state, opt, live, cfg.render, fp)
    return state, resumed


def _start(cfg: SmagaConfig, model: LbsAvatar, work: Path, fp: str) -> tuple[TrainState, torch.optim.Adam, bool]:
    """Resume from the run's saved state (its log put back as of that checkpoint), or start fresh."""
    path = work / STATE / CHECKPOINT
    if cfg.lbs.resume and path.is_file():
        try:
            state, opt = load_checkpoint(path, model, cfg.lbs, fp)
            print(f"train-lbs: resuming from {path} at iteration {state.iteration}", file=sys.stderr)
            restore_log(work, work / LOG)
            return state, opt, True
        except FingerprintMismatch:
            print(f"train-lbs: {path} is from another config; starting over", file=sys.stderr)
    shutil.rmtree(work / LOG, ignore_errors=True)
    gen = torch.Generator().manual_seed(cfg.seed)
    state = TrainState(0, gen, densify.initial_state(model.n_gaussians, model.means.device))
    return state, build_optimizer(model, cfg.lbs), False
