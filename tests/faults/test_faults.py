"""The fault suite: ordinary mistakes on the tiny ball subject, each a one-line error that names the file or key,
with every previous output left byte for byte as it was (no partial output, no silent result); a training stage
killed with kill -9 at a random point, then rerun, ends as an uninterrupted run; a second run of a busy target is
refused."""

from __future__ import annotations

import hashlib
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from smaga.config import ConfigError, compose, to_yaml
from smaga.errors import SmagaError
from smaga.io.lock import exclusive, lock_path
from smaga.io.outputs import CHECKPOINT, STATE, stage_outputs, work_dir
from smaga.stages import run_stage
from tests.helpers.spinning_ball import make_spinning_ball

BASE = ["profile=tiny", "subject.name=ball", "threads=1"]
STAGES = ("nerf4d", "distill", "graph", "train-smad", "train-smad smad=c0", "train-lbs", "evaluate", "report")


SECONDS: dict[str, float] = {}  # each stage's time in `done`, which sizes the kill tests' delays


@pytest.fixture(scope="module")
def done(tmp_path_factory) -> Path:
    """paths.root of the ball subject after every stage ran once."""
    root = tmp_path_factory.mktemp("faults")
    make_spinning_ball(root)
    for entry in STAGES:
        verb, *group = entry.split()
        start = time.perf_counter()
        run_stage(verb, compose([*BASE, f"paths.root={root}", *group]))
        SECONDS.setdefault(verb, time.perf_counter() - start)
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


def _smad_state(model_dir: Path) -> Path:
    """The checkpoint a train-smad killed mid-run would leave beside `model_dir` (its resume folder)."""
    from smaga.graph import graph_path
    from smaga.smad.stage import fingerprint

    cfg = compose([*BASE, f"paths.root={model_dir.parents[2]}"])
    key = fingerprint(cfg, [graph_path(cfg.paths, "ball"), cfg.paths.prepared("ball")])
    path = work_dir(model_dir, key) / STATE / CHECKPOINT
    path.parent.mkdir(parents=True)
    return path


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
    ("smad-checkpoint-corrupt", "train-smad", [], ("models/smad/ball", lambda p: _smad_state(p).write_bytes(b"junk")),
     r"checkpoint.pt: unreadable checkpoint"),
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
    ("threads-negative", "graph", ["threads=-1"], r"threads.*< 0"),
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


def _cli(verb: str, root: Path, **kwargs) -> list[str]:
    """A stage's command line on `root`, from a params file (what `dvc repro` runs)."""
    params = root.parent / "params.yaml"
    params.write_text(to_yaml(compose([*BASE, f"paths.root={root}"])))
    return [sys.executable, "-m", "smaga.cli", verb, "--params", str(params)]


# (verb, its outputs (the model folder first), whether it resumes, the timing fields of its JSON files)
OUTPUTS = [
    ("nerf4d", ["models/nerf4d/ball", "reports/stages/nerf4d/ball"], False, {"summary.json": ["seconds"]}),
    ("train-smad", ["models/smad/ball", "data/renders/ball/smad", "reports/stages/smad/ball"], True,
     {"summary.json": ["train_seconds", "total_seconds", "peak_rss_mb"]}),
    # resumed_from_checkpoint: how the run got there, which a kill changes by design
    ("train-lbs", ["models/lbs/ball", "data/renders/ball/lbs", "reports/stages/lbs/ball"], True,
     {"summary.json": ["train_seconds", "render_seconds", "resumed_from_checkpoint"]}),
]


def _contents(root: Path, outs: list[str], timing: dict[str, list[str]]) -> dict[str, object]:
    """Every file of the outputs: its sha256, or for a JSON file with timings its fields less those."""
    got: dict[str, object] = {}
    for p in sorted(p for out in outs for p in (root / out).rglob("*") if p.is_file()):
        if p.name in timing:
            doc = json.loads(p.read_text())
            got[str(p.relative_to(root))] = {k: v for k, v in doc.items() if k not in timing[p.name]}
        else:
            got[str(p.relative_to(root))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return got


def _leftovers(root: Path, outs: list[str]) -> list[str]:
    """Locks, journals, staged, set-aside or resume folders and temporary files beside or inside the outputs."""
    hidden = [p for out in outs for p in (root / out).parent.iterdir() if p.name.startswith(".")]
    return sorted(str(p.relative_to(root)) for p in hidden + list(root.rglob("*.tmp-*")))


def _wait_for(found: Callable[[], bool], proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + 120
    while not found() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)


def _killed_run(done: Path, root: Path, verb: str, outs: list[str], resumes: bool, delay: float) -> bool:
    """Copy `done` to `root` with old outputs unlike the new ones, start `verb` on it and SIGKILL it `delay`
    seconds after it began (a resuming stage: after its first checkpoint). False when it ended first."""
    shutil.copytree(done, root)
    for out in outs:
        shutil.rmtree(root / out)
        (root / out).mkdir()
        (root / out / "old.txt").write_text("old")
    model = root / outs[0]
    proc = subprocess.Popen(_cli(verb, root), cwd=root.parent, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for(lock_path(model).exists, proc)
    if resumes:  # so that the rerun resumes
        _wait_for(lambda: any(model.parent.glob(f".{model.name}.work-*/{STATE}/{CHECKPOINT}")), proc)
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    return proc.wait() == -signal.SIGKILL


@pytest.mark.parametrize("verb, outs, resumes, timing", OUTPUTS, ids=[o[0] for o in OUTPUTS])
def test_kill_9_at_a_random_point_then_a_rerun_equals_an_uninterrupted_run(done, tmp_path, verb, outs, resumes,
                                                                          timing):
    delay = random.Random(verb).uniform(0.05, 0.4 if resumes else 0.8) * SECONDS[verb]  # seeded
    for attempt in range(4):  # sooner each time the stage ended before its kill (a machine faster than `done`'s)
        root = tmp_path / f"root{attempt}"
        if _killed_run(done, root, verb, outs, resumes, delay / 4**attempt):
            break
    else:
        pytest.fail(f"{verb} ended before every kill")
    model = root / outs[0]
    with stage_outputs(verb, model, *[root / o for o in outs[1:]]):  # what the rerun first does
        olds = [(root / out / "old.txt").is_file() for out in outs]
    assert all(olds) or not any(olds), olds  # all old or all new
    run_stage(verb, compose([*BASE, f"paths.root={root}"]))
    assert _contents(root, outs, timing) == _contents(done, outs, timing)
    assert _leftovers(root, outs) == []


@pytest.mark.parametrize("verb, outs, resumes, timing", OUTPUTS, ids=[o[0] for o in OUTPUTS])
def test_a_run_on_a_busy_target_is_refused_in_one_line_naming_the_holder(done, tmp_path, verb, outs, resumes, timing):
    root = _copy(done, tmp_path)
    before = _digests(root)
    with exclusive(root / outs[0], verb):  # as a run of the stage holds it
        with pytest.raises(SmagaError) as err:
            run_stage(verb, compose([*BASE, f"paths.root={root}"]))
    msg = str(err.value)
    assert "\n" not in msg and str(root / outs[0]) in msg and f"pid {os.getpid()}" in msg, msg
    assert _digests(root) == before


def test_a_running_stage_refuses_a_second_one_and_its_kill_frees_the_target(done, tmp_path):
    root = _copy(done, tmp_path)
    first = subprocess.Popen(_cli("train-smad", root), cwd=tmp_path, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    try:
        _wait_for(lock_path(root / "models/smad/ball").exists, first)
        first.send_signal(signal.SIGSTOP)  # held mid-run, lock and all
        second = subprocess.run(_cli("train-smad", root), cwd=tmp_path, capture_output=True, text=True, timeout=120)
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    lines = second.stderr.strip().splitlines()
    assert second.returncode == 2 and len(lines) == 1, second.stderr[-2000:]
    assert str(root / "models/smad/ball") in lines[0] and f"pid {first.pid}" in lines[0], lines[0]
    with stage_outputs("train-smad", root / "models/smad/ball", root / "data/renders/ball/smad"):
        pass  # the kernel dropped the killed run's lock


@pytest.mark.parametrize("verb, outs, resumes, timing", OUTPUTS[1:], ids=[o[0] for o in OUTPUTS[1:]])
def test_a_failure_in_the_render_phase_leaves_every_previous_output(done, tmp_path, verb, outs, resumes, timing):
    root = _copy(done, tmp_path)  # test_view names a camera cameras.json lacks: seen only once training is over
    _json_edit(root / P / "splits.json", lambda d: d["test_view"].__setitem__("cameras", ["cam09"]))
    before = {out: _digests(root / out) for out in outs}
    with pytest.raises(SmagaError, match=r"cameras.json: camera 'cam09'") as err:
        run_stage(verb, compose([*BASE, f"paths.root={root}"]))
    assert "\n" not in str(err.value).strip()
    assert {out: _digests(root / out) for out in outs} == before
    work = [p for p in _leftovers(root, outs) if ".work-" in p]  # kept: a rerun on these inputs renders at once
    assert len(work) == 1 and _leftovers(root, outs) == work  # and nothing else is left
