"""`smaga results [--check]`: the README's results table, written from the committed metrics files.

Reads, for the subject of the params file (`subject.name`, under `paths.root`):
  reports/metrics/<subject>/<method>.json   `smaga evaluate`'s figures of every method of `evaluate.methods`
                                            (smad, lbs, smad_c0): its `test_pose` split
  data/canonical/<subject>/pgi_metrics.json `smaga distill`'s PGI figures at the canonical frame
and writes the table between the README's `<!-- results:begin -->` and `<!-- results:end -->` lines. Where
dvc.lock records a file's md5, the file must be that output, so the table is always the locked run's.

`--check` writes nothing and exits 2 when the README's table differs from the files (a test runs it), so a
README never shows numbers the repository does not hold.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
from pathlib import Path

import yaml

from smaga.errors import SmagaError
from smaga.paths import PathsConfig

BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"
SPLIT = "test_pose"  # the split the paper's headline numbers are on (new poses of the training views)
# method folder -> its row label (another method of evaluate.methods shows under its folder name)
METHODS = {
    "smad": "SMAD (`train-smad`, on PGI's Gaussians)",
    "smad_c0": "C0: PGI's Gaussians driven by the skeleton only (`train_c0`, `smad=c0`)",
    "lbs": "LBS baseline (`train-lbs`)",
}
# metrics-JSON key -> (column, format); the definitions are docs/evaluation.md's
COLUMNS = {
    "psnr": ("PSNR", "{:.2f} dB"),
    "psnr_person": ("PSNR, person pixels", "{:.2f} dB"),
    "psnr_garment": ("PSNR, garment pixels", "{:.2f} dB"),
    "ssim": ("SSIM", "{:.4f}"),
    "lpips_proxy": ("LPIPS-proxy", "{:.4f}"),
    "garment_error_mm": ("garment coverage error", "{:.1f} mm"),
    "garment_tracking_mm": ("garment tracking error", "{:.1f} mm"),
}
# pgi_metrics.json key -> its name in the PGI line
PGI = {"coverage_gaussians": "garment coverage", "precision_gaussians": "precision", "silhouette_iou": "silhouette IoU"}


def _cell(value, fmt: str) -> str:
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        return "—"
    return fmt.format(value)


def read_json(path: Path, locked: dict[Path, str]) -> dict:
    """A metrics file; SmagaError (one line, naming it) when missing, unreadable or not the locked output."""
    if not path.is_file():
        raise SmagaError(f"{path}: missing (run `dvc repro`; the table reads the committed metrics)")
    data = path.read_bytes()
    want = locked.get(path.resolve())
    if want is not None and hashlib.md5(data).hexdigest() != want:
        raise SmagaError(f"{path}: its md5 is not the one dvc.lock records (not the locked run's output)")
    try:
        doc = json.loads(data)
    except json.JSONDecodeError as err:
        raise SmagaError(f"{path}: invalid JSON ({err})") from None
    if not isinstance(doc, dict):
        raise SmagaError(f"{path}: not a JSON object")
    return doc


def locked_md5(lock: Path) -> dict[Path, str]:
    """Absolute path -> md5 of every file output dvc.lock records (empty without a lock)."""
    if not lock.is_file():
        return {}
    try:
        doc = yaml.safe_load(lock.read_text()) or {}
    except yaml.YAMLError as err:
        raise SmagaError(f"{lock}: invalid YAML ({str(err).splitlines()[0]})") from None
    out = {}
    for stage in (doc.get("stages") or {}).values():
        for entry in stage.get("outs") or []:
            md5 = entry.get("md5", "")
            if md5 and not md5.endswith(".dir"):
                out[(lock.parent / entry["path"]).resolve()] = md5
    return out


def block(paths: PathsConfig, subject: str, methods: list[str], locked: dict[Path, str] | None = None) -> str:
    """The lines between the markers: the methods' table on SPLIT and the PGI line, from the files."""
    locked = locked or {}
    shown = PathsConfig(root=".")  # the files as the README names them: relative to paths.root
    metrics = paths.reports() / "metrics" / subject
    ordered = [m for m in METHODS if m in methods] + [m for m in methods if m not in METHODS]
    methods = {m: METHODS.get(m, f"`{m}`") for m in ordered}
    lines = [
        "| method | " + " | ".join(col for col, _ in COLUMNS.values()) + " |",
        "|---" * (len(COLUMNS) + 1) + "|",
    ]
    for method, label in methods.items():
        path = metrics / f"{method}.json"
        doc = read_json(path, locked)
        if not isinstance(doc.get(SPLIT), dict):
            raise SmagaError(f"{path}: no split '{SPLIT}'")
        lines.append(f"| {label} | " + " | ".join(_cell(doc[SPLIT].get(k), fmt) for k, (_, fmt) in COLUMNS.items())
                     + " |")
    pgi_path = paths.canonical(subject) / "pgi_metrics.json"
    pgi = read_json(pgi_path, locked)
    names = ",".join(methods)
    return "\n".join([
        "<!-- written by `smaga results` from the files named below; `smaga results --check` fails when they differ -->",
        f"Subject `{subject}`, split `{SPLIT}` ({shown.reports().as_posix()}/metrics/{subject}/{{{names}}}.json):",
        "",
        *lines,
        "",
        f"PGI (`distill`, {(shown.canonical(subject) / 'pgi_metrics.json').as_posix()}): "
        + ", ".join(f"{name} {_cell(pgi.get(key), '{:.3f}')}" for key, name in PGI.items()) + ".",
    ])


def replace_block(text: str, body: str, where: str = "README") -> str:
    """text with the lines between the BEGIN and END marker lines replaced by body."""
    lines = text.split("\n")
    begins = [i for i, line in enumerate(lines) if line.strip() == BEGIN]
    ends = [i for i, line in enumerate(lines) if line.strip() == END]
    if len(begins) != 1 or len(ends) != 1 or ends[0] < begins[0]:
        raise SmagaError(f"{where}: needs one `{BEGIN}` line and, after it, one `{END}` line where the results "
                         f"table goes (found {len(begins)} and {len(ends)})")
    return "\n".join(lines[: begins[0] + 1] + body.split("\n") + lines[ends[0]:])


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="smaga results", description="the README's results table from the committed "
                                "metrics (reports/metrics/<subject>/*.json, data/canonical/<subject>/pgi_metrics.json)")
    p.add_argument("--check", action="store_true", help="write nothing; exit 2 when the README's table is stale")
    p.add_argument("--params", default="params.yaml", help="the params file naming the subject and paths.root")
    p.add_argument("--readme", default="README.md", help="the file holding the results markers")
    p.add_argument("--lock", default="dvc.lock", help="the metrics must be the outputs it records (skipped if absent)")
    p.add_argument("overrides", nargs="*", help="params overrides, e.g. paths.root=DIR")
    return p


def main(argv: list[str]) -> None:
    from smaga.config import load_params
    from smaga.io.atomic import write_text

    args = _parser().parse_args(argv)
    cfg = load_params(args.params, args.overrides)
    readme = Path(args.readme)
    if not readme.is_file():
        raise SmagaError(f"{readme}: not found")
    text = readme.read_text()
    body = block(cfg.paths, cfg.subject.name, cfg.evaluate.methods, locked_md5(Path(args.lock)))
    new = replace_block(text, body, str(readme))
    if args.check:
        if new != text:
            raise SmagaError(f"{readme}: the results table differs from the committed metrics; run `smaga results`")
        print(f"{readme}: the results table matches the metrics")
    elif new != text:
        write_text(readme, new)
        print(f"{readme}: results table written")
    else:
        print(f"{readme}: results table already up to date")
