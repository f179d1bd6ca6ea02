"""`smaga nerf4d`: train the 4D NeRF on the `train` split of a prepared subject.

Writes <root>/models/nerf4d/<subject>/: checkpoint.pt (networks, normalisation, visual hull), metrics.json
(silhouette IoU on the training frames, timings) and live/ (DVCLive training log), published in one step
at the end (smaga.io.outputs).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from smaga.config import SmagaConfig
from smaga.io.outputs import stage_outputs
from smaga.io.subject import PreparedSubject
from smaga.nerf4d.model import CHECKPOINT, METRICS, save_checkpoint, silhouette_iou
from smaga.nerf4d.training import provenance, setup, train


def run(cfg: SmagaConfig) -> None:
    # no resume: a killed run starts over, and what it staged is deleted by the next one's recovery
    with stage_outputs("nerf4d", cfg.paths.models("nerf4d", cfg.subject.name)) as outs, outs.publish() as (tmp,):
        metrics = _train(cfg, tmp)
    print(f"nerf4d: {cfg.subject.name}: silhouette IoU {metrics['silhouette_iou_mean']:.3f}, "
          f"{metrics['seconds']['total']:.0f} s")


def _train(cfg: SmagaConfig, out: Path) -> dict:
    """Train and write the checkpoint, metrics and log into the staged folder `out`; returns the metrics."""
    from dvclive import Live

    c = cfg.nerf4d
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    start = time.perf_counter()
    s = setup(cfg, subject)
    with Live(dir=str(out / "live"), dvcyaml=False, save_dvc_exp=False) as live:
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
    (out / METRICS).write_text(json.dumps(metrics, indent=1))
    return metrics
