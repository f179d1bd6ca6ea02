"""`smaga nerf4d`: train the 4D NeRF on the `train` split of a prepared subject.

Writes <root>/models/nerf4d/<subject>/checkpoint.pt (networks, normalisation, visual hull; DVC's cache) and
<root>/reports/stages/nerf4d/<subject>/: summary.json (silhouette IoU on the training frames, final losses,
timings) and dvclive/ (the training log), both in git; published in one step at the end (smaga.io.outputs).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from smaga.config import SmagaConfig
from smaga.io.outputs import LOG, SUMMARY, stage_outputs
from smaga.io.subject import PreparedSubject
from smaga.nerf4d.model import CHECKPOINT, save_checkpoint, silhouette_iou
from smaga.nerf4d.training import provenance, setup, train


def run(cfg: SmagaConfig) -> None:
    # no resume: a killed run starts over, and what it staged is deleted by the next one's recovery
    name = cfg.subject.name
    report = cfg.paths.stage_report("nerf4d", name)
    report.parent.mkdir(parents=True, exist_ok=True)
    with (stage_outputs("nerf4d", cfg.paths.models("nerf4d", name), report) as outs,
          outs.publish() as (model_dir, report_dir)):
        metrics = _train(cfg, model_dir, report_dir)
    print(f"nerf4d: {cfg.subject.name}: silhouette IoU {metrics['silhouette_iou_mean']:.3f}, "
          f"{metrics['seconds']['total']:.0f} s")


def _train(cfg: SmagaConfig, out: Path, report: Path) -> dict:
    """Train and write the checkpoint into the staged folder `out`, the summary and log into `report`; returns
    the summary."""
    from dvclive import Live

    c = cfg.nerf4d
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    start = time.perf_counter()
    s = setup(cfg, subject)
    # dvc.yaml declares the log's metrics and plots in this stage's entry (DVCLive in a pipeline): dvcyaml=True
    # would rewrite the committed dvc.yaml on every run
    with Live(dir=str(report / LOG), dvcyaml=False, save_dvc_exp=False) as live:
        last = train(s.model, s.warp, s.views, s.grid, s.occ, s.near, s.far, c, cfg.seed, live=live)
        t_train = time.perf_counter() - start - s.hull_seconds
        ious = silhouette_iou(s.model, s.warp, s.views, s.grid, s.occ, s.near, s.far, c.samples, c.iou_stride)
        live.log_metric("eval/silhouette_iou", float(np.mean(ious)), plot=False)
    save_checkpoint(out / CHECKPOINT, s.model, s.grid, s.occ, provenance(cfg, subject, s))
    metrics = {
        "silhouette_iou_mean": float(np.mean(ious)),
        "silhouette_iou_min": float(np.min(ious)),
        "iou_frames": len(ious),
        "hull_voxels": int(s.occ.sum()),
        "final_losses": last,
        "seconds": {"hull": s.hull_seconds, "train": t_train, "total": time.perf_counter() - start},
        "threads": cfg.threads,
    }
    (report / SUMMARY).write_text(json.dumps(metrics, indent=1))
    return metrics
