"""The fault suite: ordinary mistakes on the tiny ball subject, each a one-line error that names the file or key,
with every previous output left byte for byte as it was (no partial output, no silent result)."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from smaga.config import ConfigError, compose
from smaga.errors import SmagaError
from smaga.stages import run_stage
from tests.helpers.spinning_ball import make_spinning_ball

BASE = ["profile=tiny", "subject.name=ball", "threads=1"]
STAGES = ("nerf4d", "distill", "graph", "train-smad", "train-smad smad=c0", "train-lbs", "evaluate", "report")


@pytest.fixture(scope="module")
def done(tmp_path_factory) -> Path:
    """paths.root of the ball subject after every stage ran once."""
    root = tmp_path_factory.mktemp("faults")
    make_spinning_ball(root)
    for entry in STAGES:
        verb, *group = entry.split()
        run_stage(verb, compose([*BASE, f"paths.root={root}", *group]))
    return root


def _digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def _json_edit(path: Path, edit: Callable[[dict], None]) -> None:
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))


def _npz_edit(path: Path, edit: Callable[[dict], None]) -> None:
    with np.load(path) as z:
        d = {k: z[k] for k in z.files}
    edit(d)
    with open(path, "wb") as f:
        np.savez(f, **d)


def _small_png(path: Path) -> None:
    from smaga.io.images import write_image

    write_image(path, np.zeros((3, 5, 3)))


def _ply_colours_nan(path: Path) -> None:
    from smaga.io.ply import read_ply, write_ply

    g = read_ply(path)
    g.sh_dc[0, 0] = np.nan
    write_ply(path, g)


P = "data/prepared/ball"
CANON = "data/canonical/ball/gaussians.ply"

# (id, stage, overrides, what to break (relative path, function of the path) or None, the error's pattern)
CASES = [
    ("poses-truncated", "nerf4d", [], (f"{P}/poses.npz", lambda p: p.write_bytes(p.read_bytes()[:200])),
     r"poses.npz: not a pose file"),
    ("poses-nan", "nerf4d", [], (f"{P}/poses.npz", lambda p: _npz_edit(p, lambda d: d["transl"].__setitem__(0, np.nan))),
     r"poses.npz: rest_joints, rotations or transl has NaN"),
    ("poses-nan-template", "template", [],
     (f"{P}/poses.npz", lambda p: _npz_edit(p, lambda d: d["rotations"].__setitem__(0, np.inf))), r"poses.npz: .*NaN"),
    ("poses-missing", "train-lbs", [], (f"{P}/poses.npz", lambda p: p.unlink()), r"poses.npz: missing"),
    ("K-nan-nerf4d", "nerf4d", [], (f"{P}/cameras.json", lambda p: _json_edit(
        p, lambda d: d["cameras"]["cam00"]["K"][0].__setitem__(0, float("nan")))), r"cameras.json: camera cam00: K or w2c"),
    ("K-nan-lbs", "train-lbs", [], (f"{P}/cameras.json", lambda p: _json_edit(
        p, lambda d: d["cameras"]["cam00"]["K"][0].__setitem__(0, float("nan")))), r"cameras.json: camera cam00"),
    ("K-nan-evaluate", "evaluate", [], (f"{P}/cameras.json", lambda p: _json_edit(
        p, lambda d: d["cameras"]["cam01"]["w2c"][0].__setitem__(3, float("inf")))), r"cameras.json: camera cam01"),
    ("K-nan-smad", "train-smad", [], (f"{P}/cameras.json", lambda p: _json_edit(
        p, lambda d: d["cameras"]["cam00"]["K"][1].__setitem__(1, float("nan")))), r"cameras.json: camera cam00"),
    ("cameras-bad-json", "train-lbs", [], (f"{P}/cameras.json", lambda p: p.write_text("{")), r"cameras.json: invalid JSON"),
    ("cameras-shape", "nerf4d", [], (f"{P}/cameras.json", lambda p: _json_edit(
        p, lambda d: d["cameras"]["cam00"].__setitem__("K", [[1, 0], [0, 1]]))), r"cameras.json: camera cam00: K \(2, 2\)"),
    ("cameras-size", "train-lbs", [], (f"{P}/cameras.json", lambda p: _json_edit(
        p, lambda d: d["cameras"]["cam00"].__setitem__("width", 0))), r"cameras.json: camera cam00: size 0x"),
    ("splits-bad-json", "nerf4d", [], (f"{P}/splits.json", lambda p: p.write_text("[1,")), r"splits.json: invalid JSON"),
    ("splits-bad-entry", "train-smad", [], (f"{P}/splits.json", lambda p: _json_edit(
        p, lambda d: d["train"].pop("sequences"))), r"splits.json: split 'train'"),
    ("ply-colour-nan", "graph", [], (CANON, _ply_colours_nan), r"gaussians.ply: non-finite Gaussian colours_dc"),
    ("ply-header", "graph", [], (CANON, lambda p: p.write_bytes(p.read_bytes().replace(
        b"element vertex ", b"element vertex abc", 1))), r"gaussians.ply: bad element line"),
    ("ply-not-ply", "graph", [], (CANON, lambda p: p.write_bytes(b"hello")), r"gaussians.ply: not a PLY file"),
    ("ply-missing", "graph", [], (CANON, lambda p: p.unlink()), r"gaussians.ply: canonical Gaussians not found"),
    ("template-missing", "train-lbs", [], ("data/template/ball/template.npz", lambda p: p.unlink()),
     r"template.npz: missing"),
    ("template-garbage", "distill", [], ("data/template/ball/template.npz", lambda p: p.write_bytes(b"PK\x03\x04junk")),
     r"template.npz: not a body template"),
    ("nerf4d-missing", "distill", [], ("models/nerf4d/ball", shutil.rmtree), r"nerf4d"),
    ("graph-missing", "train-smad", [], ("data/graph/ball", shutil.rmtree), r"graph"),
    ("renders-missing", "evaluate", [], ("data/renders/ball/lbs", shutil.rmtree), r"renders/ball/lbs"),
    ("metrics-missing", "report", [], ("reports/metrics/ball/smad.json", lambda p: p.unlink()),
     r"smad.json: missing"),
    ("metrics-bad-json", "report", [], ("reports/metrics/ball/lbs.json", lambda p: p.write_text("{")), r"lbs.json: invalid JSON"),
    ("frame-missing-nerf4d", "nerf4d", [], (f"{P}/frames/cam00/00001.png", lambda p: p.unlink()), r"00001.png: missing frame"),
    ("frame-missing-lbs", "train-lbs", [], (f"{P}/frames/cam00/00002.png", lambda p: p.unlink()), r"00002.png: missing frame"),
    ("frame-missing-smad", "train-smad", [], (f"{P}/frames/cam00/00003.png", lambda p: p.unlink()), r"00003.png: missing"),
    ("frame-corrupt", "train-lbs", [], (f"{P}/frames/cam00/00001.png", lambda p: p.write_bytes(b"\x89PNG broken")),
     r"00001.png: cannot read image"),
    ("mask-missing", "nerf4d", [], (f"{P}/masks/cam00/00001.png", lambda p: p.unlink()), r"00001.png: missing mask"),
    ("mask-missing-evaluate", "evaluate", [], (f"{P}/masks/cam00/00001.png", lambda p: p.unlink()), r"00001.png: missing mask"),
    ("split-frame-missing-lbs", "train-lbs", [], (f"{P}/splits.json", lambda p: _json_edit(
        p, lambda d: d["train"]["sequences"][0]["frames"].append(999))), r"999|frame"),
    ("split-frame-missing-smad", "train-smad", [], (f"{P}/splits.json", lambda p: _json_edit(
        p, lambda d: d["train"]["sequences"][0]["frames"].append(999))), r"999|frame"),
    ("split-camera-missing", "train-lbs", [], (f"{P}/splits.json", lambda p: _json_edit(
        p, lambda d: d["train"].__setitem__("cameras", ["cam07"]))), r"cam07"),
    ("render-missing", "evaluate", [], ("data/renders/ball/smad/train/cam00/00001.png", lambda p: p.unlink()),
     r"00001.png"),
    ("render-wrong-size", "evaluate", [], ("data/renders/ball/lbs/train/cam00/00001.png", lambda p: _small_png(p)),
     r"00001.png"),
    ("centres-wrong-shape", "evaluate", [], ("data/renders/ball/smad_c0/train/centres.npy",
                                             lambda p: np.save(p, np.zeros((2, 3)))), r"centres.npy"),
    ("graph-corrupt", "train-smad", [], ("data/graph/ball/graph.npz", lambda p: p.write_bytes(b"junk")), r"graph.npz"),
    ("nerf4d-checkpoint-corrupt", "distill", [], ("models/nerf4d/ball/checkpoint.pt", lambda p: p.write_bytes(b"junk")),
     r"checkpoint.pt"),
    ("smad-checkpoint-corrupt", "train-smad", [], ("models/smad/ball/checkpoint.pt", lambda p: p.write_bytes(b"junk")),
     r"checkpoint.pt"),
    ("frames-csv-missing", "report", [], ("reports/metrics/ball/lbs.frames.csv", lambda p: p.unlink()), r"lbs.frames.csv"),
    ("ball-is-no-anny-rig", "template", [], (f"{P}/meta.json", lambda p: None), r"poses.npz: its 3 joints .* anny rig"),
]

CONFIG_CASES = [
    ("nerf4d-zero-iterations", "nerf4d", ["nerf4d.iterations=0"], r"nerf4d.iterations"),
    ("nerf4d-zero-rays", "nerf4d", ["nerf4d.rays=0"], r"nerf4d.rays"),
    ("smad-zero-iterations", "train-smad", ["smad.train.iterations=0"], r"smad.train.iterations"),
    ("lbs-zero-iterations", "train-lbs", ["lbs.train.iterations=0"], r"lbs.train.iterations"),
    ("rho-a-nan", "graph", ["graph.rho_a_scale=nan"], r"graph.rho_a_scale"),
    ("graph-one-node", "graph", ["graph.n_nodes=1"], r"graph.n_nodes"),
    ("threads-zero", "graph", ["threads=0"], r"threads"),
    ("unknown-key", "graph", ["graph.nodes=10"], r"graph.nodes"),
    ("wrong-type", "train-smad", ["smad.tau_v=abc"], r"smad.tau_v"),
    ("skinning-mode", "train-lbs", ["lbs.skinning.mode=nearst"], r"lbs.skinning.mode"),
    ("template-rig", "template", ["template.rig=smpl"], r"template.rig"),
    ("template-source", "template", ["template.source=scan"], r"template.source"),
    ("evaluate-mask-mode", "evaluate", ["evaluate.mask_mode=soft"], r"evaluate.mask_mode"),
]


def _copy(done: Path, tmp_path: Path) -> Path:
    root = tmp_path / "root"
    shutil.copytree(done, root)
    return root


@pytest.mark.parametrize("case, stage, overrides, breaks, pattern", CASES, ids=[c[0] for c in CASES])
def test_a_broken_input_is_one_line_and_touches_no_output(done, tmp_path, case, stage, overrides, breaks, pattern):
    root = _copy(done, tmp_path)
    rel, corrupt = breaks
    corrupt(root / rel)
    before = _digests(root)
    verb, *group = stage.split()
    with pytest.raises(SmagaError, match=pattern) as err:
        run_stage(verb, compose([*BASE, f"paths.root={root}", *group, *overrides]))
    assert "\n" not in str(err.value).strip()
    assert _digests(root) == before  # nothing written, nothing replaced, no temp folder left


@pytest.mark.parametrize("case, stage, overrides, pattern", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_a_bad_setting_fails_at_composition(done, tmp_path, case, stage, overrides, pattern):
    with pytest.raises(ConfigError, match=pattern) as err:
        compose([*BASE, f"paths.root={tmp_path}", *overrides])
    assert "\n" not in str(err.value).strip()


CLI_CASES = [
    ("params-bad-yaml", lambda tmp: ["graph", "--params", str(_text(tmp / "p.yaml", "seed: [1,\n"))], r"p.yaml: not valid YAML"),
    ("params-missing", lambda tmp: ["graph", "--params", str(tmp / "none.yaml")], r"none.yaml: params file not found"),
    ("device-cuda", lambda tmp: ["graph", f"paths.root={tmp}", "device=cuda"], r"device=cuda: this torch build sees no"),
    ("root-is-a-file", lambda tmp: ["graph", f"paths.root={_text(tmp / 'f', '')}"], r"paths.root.*is a file"),
    ("unknown-verb", lambda tmp: ["trian-smad"], r"unknown verb 'trian-smad'"),
]


def _text(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.parametrize("case, args, pattern", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_the_cli_exits_2_with_one_line(case, args, pattern, tmp_path):
    import re
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "smaga.cli", *args(tmp_path)], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and re.search(pattern, lines[0]), proc.stderr[-2000:]


@pytest.mark.parametrize("stage, files", [
    ("nerf4d", ["models/nerf4d/ball/checkpoint.pt"]),
    ("train-smad", ["models/smad/ball/checkpoint.pt", "models/smad/ball/model.pt"]),
    ("train-lbs", ["models/lbs/ball/checkpoint.pt"]),
])
def test_two_identical_runs_write_byte_identical_model_files(done, tmp_path, stage, files):
    out = []
    for k in range(2):
        root = tmp_path / f"run{k}"
        shutil.copytree(done, root, ignore=shutil.ignore_patterns("checkpoint.pt", "model.pt"))
        run_stage(stage, compose([*BASE, f"paths.root={root}"]))
        out.append([(root / f).read_bytes() for f in files])
    assert out[0] == out[1]
