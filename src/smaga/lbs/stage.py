"""`smaga train-lbs`: train the LBS baseline on the train split, then render every requested split.

Reads  <root>/data/prepared/<subject>/ (frames, cameras, poses.npz, splits.json; never gt/)
       <root>/data/template/<subject>/template.npz (the body template of `smaga template`)
Writes <root>/models/lbs/<subject>/     checkpoint.pt (resume), dvclive/ (training log), summary.json
       <root>/data/renders/<subject>/lbs/<split>/...   renders and centres.npy for `evaluate`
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
from smaga.io.atomic import atomic_dir, write_text
from smaga.io.digest import content_digest
from smaga.io.subject import PreparedSubject, present_splits
from smaga.template import template_file
from smaga.lbs import densify
from smaga.lbs.data import canonical_frame, train_views
from smaga.lbs.model import LbsAvatar
from smaga.lbs.renders import render_split
from smaga.lbs.template import load_template
from smaga.lbs.train import CHECKPOINT, FingerprintMismatch, TrainState, build_optimizer, load_checkpoint, train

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

    out_dir = cfg.paths.models("lbs", cfg.subject.name)
    out_dir.mkdir(parents=True, exist_ok=True)
    fp = fingerprint(cfg, subject.root, template_path)
    state, opt, resumed = _start(cfg, model, out_dir, fp)
    from dvclive import Live

    start = time.perf_counter()
    with Live(dir=str(out_dir / "dvclive"), dvcyaml=False, save_dvc_exp=False, resume=resumed) as live:
        state = train(model, data, cfg.lbs, out_dir, state, opt, live, rcfg, fp)
    train_s = time.perf_counter() - start

    model.eval()
    start = time.perf_counter()
    scores = {}
    with atomic_dir(cfg.paths.renders(METHOD, cfg.subject.name)) as tmp:
        for name in rendered:
            (tmp / name).mkdir()
            scores[name] = render_split(model, subject, name, canonical, tmp / name, rcfg, device)
    summary = {
        "method": METHOD, "subject": cfg.subject.name, "iterations": state.iteration,
        "gaussians": model.n_gaussians, "resumed_from_checkpoint": resumed, "train_seconds": train_s,
        "render_seconds": time.perf_counter() - start, "l1_history": state.history,
        "psnr_lbs_internal": {k: v["psnr"] for k, v in scores.items()}, "splits_absent": absent,
    }  # fmt: skip
    write_text(out_dir / "summary.json", json.dumps(summary, indent=1))
    for name, s in scores.items():
        print(f"train-lbs: {name}: PSNR {s['psnr']:.2f} dB over {s['images']} images", file=sys.stderr)


def _start(cfg: SmagaConfig, model: LbsAvatar, out_dir, fp: str) -> tuple[TrainState, torch.optim.Adam, bool]:
    """Resume from a matching checkpoint, or start fresh (clearing a stale log)."""
    path = out_dir / CHECKPOINT
    if cfg.lbs.resume and path.is_file():
        try:
            state, opt = load_checkpoint(path, model, cfg.lbs, fp)
            print(f"train-lbs: resuming from {path} at iteration {state.iteration}", file=sys.stderr)
            return state, opt, True
        except FingerprintMismatch:
            print(f"train-lbs: {path} is from another config; starting over", file=sys.stderr)
    shutil.rmtree(out_dir / "dvclive", ignore_errors=True)
    gen = torch.Generator().manual_seed(cfg.seed)
    state = TrainState(0, gen, densify.initial_state(model.n_gaussians, model.means.device))
    return state, build_optimizer(model, cfg.lbs), False
