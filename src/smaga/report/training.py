"""Training curves of the report: the losses each training stage logged with DVCLive, one figure per stage.

A stage's log is `paths.stage_report(<stage>, <subject>) / "dvclive"` as DVCLive writes it: one
`plots/metrics/train/<loss>.tsv` per loss, tab-separated, read by column name (`step`, `<loss>`; some DVCLive
versions add `timestamp`). A stage without a log (an extracted capture evaluated without training) is shown
as absent, not an error; a log that is there but unreadable is.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.outputs import LOG
from smaga.report import plots

# the losses plotted: the total and the photometric one (train-lbs logs its photometric loss as `l1`)
LOSSES = ("total", "rgb", "l1")


def read_curve(path: Path, loss: str) -> pd.DataFrame:
    """The `step` and `loss` columns of one DVCLive .tsv, sorted by step (fails naming the file)."""
    try:
        table = pd.read_csv(path, sep="\t")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise SmagaError(f"{path}: not a DVCLive .tsv ({str(err).splitlines()[0]})") from None
    missing = [c for c in ("step", loss) if c not in table.columns]
    if missing:
        raise SmagaError(f"{path}: no column {missing[0]!r} (header: {', '.join(map(str, table.columns))})")
    curve = table[["step", loss]]
    numeric = curve.apply(pd.to_numeric, errors="coerce")
    if numeric.isna().to_numpy().any():
        raise SmagaError(f"{path}: non-numeric value in column 'step' or {loss!r}")
    return numeric.sort_values("step", kind="stable").reset_index(drop=True)


def stage_curves(log: Path) -> dict[str, pd.DataFrame]:
    """loss -> its curve, for the LOSSES the log at `log` holds with at least one row."""
    folder = log / "plots" / "metrics" / "train"
    curves = {loss: read_curve(folder / f"{loss}.tsv", loss) for loss in LOSSES if (folder / f"{loss}.tsv").is_file()}
    return {loss: c for loss, c in curves.items() if len(c)}


def training_stages(cfg: SmagaConfig) -> list[str]:
    """The training stages shown: the 4D NeRF, then each method of `evaluate.methods` (no duplicates)."""
    return list(dict.fromkeys(["nerf4d", *cfg.evaluate.methods]))


def training_section(cfg: SmagaConfig, subject: str) -> list[dict]:
    """Per training stage `{stage, log, uri}`: the curve figure's PNG URI, or None (then `absent` says why)."""
    out = []
    for stage in training_stages(cfg):
        log = cfg.paths.stage_report(stage, subject) / LOG
        curves = stage_curves(log) if log.is_dir() else {}
        absent = None
        if not log.is_dir():
            absent = "no training log"
        elif not curves:
            absent = f"the log has none of the losses {', '.join(LOSSES)}"
        uri = None if absent else plots.training_plot(curves, f"{stage}: training losses")
        out.append({"stage": stage, "log": str(log.relative_to(cfg.paths.base)), "uri": uri, "absent": absent})
    return out
