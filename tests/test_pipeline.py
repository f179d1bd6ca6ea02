"""End to end: the whole `dvc repro` under profile=tiny in a temporary copy of the repo.

Every stage that joins dvc.yaml is exercised here, so CI runs the full pipeline on every change. The tiny
`dvc repro` is the cost: it runs once per module (`built`), and each test gets a copy of the built repo of
its own (`tiny_repo`), so the tests run in any order and alone (`pytest tests/test_pipeline.py::<test>`).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.helpers import REPO, sh_ok, stages_ran


@dataclass(frozen=True)
class Built:
    """A git copy of the working tree, params.yaml composed under profile=tiny, after two `dvc repro`."""

    repo: Path
    env: dict[str, str]
    first: str  # the log of the first `dvc repro` (every stage)
    second: str  # the log of the second (nothing to run)


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Built:
    dest = tmp_path_factory.mktemp("e2e") / "repo"
    files = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=REPO, capture_output=True, text=True
    ).stdout.split()
    for rel in files:
        src = REPO / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}", DVC_NO_ANALYTICS="1")
    params = subprocess.run(
        [sys.executable, "-m", "smaga.cli", "params", "profile=tiny"], cwd=dest, env=env, capture_output=True, text=True
    )
    assert params.returncode == 0, params.stderr
    (dest / "params.yaml").write_text(params.stdout)
    sh_ok(["git", "init", "-q"], dest, env)
    sh_ok(["git", "-c", "user.name=t", "-c", "user.email=t@t", "add", "-A"], dest, env)
    sh_ok(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "e2e"], dest, env)
    first = sh_ok([sys.executable, "-m", "dvc", "repro"], dest, env)
    second = sh_ok([sys.executable, "-m", "dvc", "repro"], dest, env)
    return Built(dest, env, first, second)


@pytest.fixture()
def tiny_repo(built: Built, tmp_path) -> tuple[Path, dict[str, str]]:
    """A copy of the built repo (outputs, DVC cache and lock, git) for one test to change as it likes."""
    repo = tmp_path / "repo"
    shutil.copytree(built.repo, repo, symlinks=True)
    return repo, built.env


def test_dvc_repro_tiny_runs_every_stage_then_is_a_no_op(built):
    stages = set(yaml.safe_load((built.repo / "dvc.yaml").read_text())["stages"])
    methods = yaml.safe_load((built.repo / "params.yaml").read_text())["evaluate"]["methods"]
    assert set(methods) == {"smad", "lbs", "smad_c0"}
    expected = {s for s in stages if s != "evaluate"} | {f"evaluate@{m}" for m in methods}
    assert stages_ran(built.first) == expected, built.first[-2000:]
    prepared = built.repo / "data" / "prepared" / "skirt_long"
    assert (built.repo / "reports" / "index.html").is_file()
    assert (prepared / "splits.json").is_file() and (prepared / "gt" / "garment_vertices.npy").is_file()
    assert stages_ran(built.second) == set(), built.second[-2000:]


def test_a_copy_of_the_built_repo_is_up_to_date(tiny_repo):
    """What every test below starts from: the copy's outputs match its dvc.lock (nothing is stale)."""
    repo, env = tiny_repo
    status = yaml.safe_load(sh_ok([sys.executable, "-m", "dvc", "status", "dvc.yaml", "--json"], repo, env)) or {}
    assert status == {}, status


def test_experiment_headroom_scores_the_trained_model(tiny_repo):
    """The tiny model's nodes on their own and on the ground-truth motion."""
    repo, env = tiny_repo
    out = sh_ok([sys.executable, "-m", "smaga.cli", "experiment", "headroom", "--epochs", "1", "--threads", "1",
                 "--json", "--modes", "model,gt,gt_garment@0.5", "profile=tiny", f"paths.root={repo}"], repo, env)
    res = json.JSONDecoder().raw_decode(out[out.index("{"):])[0]
    assert set(res) == {"model", "gt", "gt_garment@0.5", "nodes"}
    assert 0 < res["nodes"]["garment"] < res["nodes"]["total"]
    splits = ("train", "test_pose", "test_view", "ood")
    for mode in ("model", "gt", "gt_garment@0.5"):
        errors = {f"{s}_{g}_mm" for s in splits for g in ("garment", "body")}
        assert set(res[mode]) == {"train_l1", *splits, *errors}
        assert all(10 < res[mode][s] < 80 for s in splits), res
    for s in splits:  # the ground truth has no error; halfway to it, half the model's
        assert res["gt"][f"{s}_garment_mm"] == 0 and res["gt"][f"{s}_body_mm"] == 0
        half = pytest.approx(0.5 * res["model"][f"{s}_garment_mm"], rel=1e-3)
        assert res["gt_garment@0.5"][f"{s}_garment_mm"] == half
        assert res["gt_garment@0.5"][f"{s}_body_mm"] == res["model"][f"{s}_body_mm"]


def test_presets_pipeline_runs_a_preset_through_every_stage_then_the_tables(tiny_repo):
    """pipelines/presets/dvc.yaml on one preset (the tight control): its stages, then a table of both subjects."""
    import pandas as pd

    repo, env = tiny_repo
    _edit_params(repo, lambda p: p["presets"].update(subjects={"tight": p["presets"]["subjects"]["tight"]}))
    pipeline = repo / "pipelines" / "presets" / "dvc.yaml"
    stages = yaml.safe_load(pipeline.read_text())["stages"]
    first = sh_ok([sys.executable, "-m", "dvc", "repro", str(pipeline)], repo, env)
    prefix = "pipelines/presets/dvc.yaml:"
    expected = {f"{prefix}{s}@tight" for s in stages if s != "preset-tables"} | {f"{prefix}preset-tables"}
    assert stages_ran(first) == expected, first[-2000:]  # the main subject's stages are not rerun
    pgi = pd.read_csv(repo / "reports" / "presets" / "pgi.csv")
    assert list(pgi["subject"]) == ["skirt_long", "tight"]
    ours = json.loads((repo / "data" / "canonical" / "tight" / "pgi_metrics.json").read_text())
    # the tables hold 6 significant digits (float_format %.6g): up to 5e-6 relative from the JSON's value
    assert pgi.loc[1, "coverage"] == pytest.approx(ours["coverage_gaussians"], rel=1e-5)
    methods = pd.read_csv(repo / "reports" / "presets" / "methods.csv")
    assert set(methods["subject"]) == {"skirt_long", "tight"} and methods["control"].tolist().count(True) > 0
    second = sh_ok([sys.executable, "-m", "dvc", "repro", str(pipeline)], repo, env)
    assert stages_ran(second) == set(), second[-2000:]


def _edit_params(repo: Path, edit) -> None:
    params = yaml.safe_load((repo / "params.yaml").read_text())
    edit(params)
    (repo / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))


def test_an_evaluation_setting_reruns_only_evaluation(tiny_repo):
    repo, env = tiny_repo
    _edit_params(repo, lambda p: p["evaluate"]["motion"].update(spike_factor=3.0))
    out = sh_ok([sys.executable, "-m", "dvc", "repro"], repo, env)
    assert stages_ran(out) == {"evaluate@smad", "evaluate@lbs", "evaluate@smad_c0", "report"}, out[-2000:]


def test_rerunning_prepare_on_the_same_settings_leaves_everything_after_it_cached(tiny_repo):
    repo, env = tiny_repo
    out = sh_ok([sys.executable, "-m", "dvc", "repro", "-f", "prepare"], repo, env)
    assert stages_ran(out) == {"prepare"}, out[-2000:]
    # byte-identical frames and meta.json (no timings in it): the same hash, so nothing downstream is stale
    status = yaml.safe_load(sh_ok([sys.executable, "-m", "dvc", "status", "dvc.yaml", "--json"], repo, env)) or {}
    assert status == {}, status


def test_a_garment_change_reruns_the_subject(tiny_repo):
    repo, env = tiny_repo
    _edit_params(repo, lambda p: p["subject"]["garment"].update(length=float(p["subject"]["garment"]["length"]) * 0.9))
    status = yaml.safe_load(sh_ok([sys.executable, "-m", "dvc", "status", "dvc.yaml", "--json"], repo, env)) or {}
    assert set(status) == {"prepare"}, status  # downstream stages change only once prepare's output does
    out = sh_ok([sys.executable, "-m", "dvc", "repro", "prepare"], repo, env)
    assert stages_ran(out) == {"prepare"}


def test_a_video_capture_runs_through_every_stage_without_ground_truth(tiny_repo):
    """The tiny subject exported as a capture arrives (mp4, PNG masks, a pose file with its cameras, a takes
    file), extracted with `source=video` and run by `dvc repro` to the report, with no gt/ anywhere."""
    repo, env = tiny_repo
    capture = repo / "data" / "raw" / "capture"
    sh_ok([sys.executable, "-m", "smaga.cli", "export-capture", "data/prepared/skirt_long", str(capture)], repo, env)
    assert not (capture / "gt").exists() and (capture / "cam00.mp4").is_file()
    c = "data/raw/capture"
    params = subprocess.run(
        [sys.executable, "-m", "smaga.cli", "params", "profile=tiny", "subject=custom", "subject.name=capture",
         "extract.source=video", f"extract.input={c}/cam00.mp4", "extract.mask.method=files",
         f"extract.mask.path={c}/masks", f"extract.poses.file={c}/poses.npz", f"extract.takes={c}/takes.json",
         "extract.crop=false", "extract.resolution=0"], cwd=repo, env=env, capture_output=True, text=True)
    assert params.returncode == 0, params.stderr
    (repo / "params.yaml").write_text(params.stdout)
    out = sh_ok([sys.executable, "-m", "dvc", "repro"], repo, env)
    stages = set(yaml.safe_load((repo / "dvc.yaml").read_text())["stages"])
    methods = ("smad", "lbs", "smad_c0")
    assert stages_ran(out) == {s for s in stages if s != "evaluate"} | {f"evaluate@{m}" for m in methods}, out[-2000:]
    prepared = repo / "data" / "prepared" / "capture"
    assert not (prepared / "gt").exists()  # the guard: no stage could have read ground truth
    original = yaml.safe_load((repo / "data" / "prepared" / "skirt_long" / "splits.json").read_text())
    extracted = yaml.safe_load((prepared / "splits.json").read_text())
    assert extracted["test_pose"] == original["test_pose"]  # the takes file kept the sequences and unscored frames
    fit = json.loads((repo / "data" / "template" / "capture" / "fit.json").read_text())
    assert fit["joint_error_max_mm"] < 0.1  # the pose file's skeleton is the benchmark's own anny body
    for m in methods:
        doc = json.loads((repo / "reports" / "metrics" / "capture" / f"{m}.json").read_text())
        assert doc["protocol"]["geometry"] == "no ground truth" and doc["protocol"]["splits_absent"] == ["test_view",
                                                                                                         "ood"]
        assert 10 < doc["test_pose"]["psnr"] < 40 and "garment_tracking_mm" not in doc["test_pose"]
    page = (repo / "reports" / "index.html").read_text()
    assert all(f"<th>{m}</th>" in page for m in methods) and 'id="not-measured"' in page


def _animate(repo: Path, env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "smaga.cli", "animate", "--params", "params.yaml", *args],
                          cwd=repo, env=env, capture_output=True, text=True)


def test_animate_drives_every_trained_method_with_a_new_motion(built, tmp_path):
    """A DeepMimic clip the benchmark never uses, the three methods side by side from an orbiting camera: the
    mp4 decodes with every frame, one .ply per frame and method reads back with plyfile as the trajectories."""
    import plyfile

    from smaga.io.video import LABEL_HEIGHT, read_video

    out = tmp_path / "anim"
    proc = _animate(built.repo, built.env, "motion=cartwheel", "methods=[smad,c0,lbs]", "camera=orbit",
                    "max_frames=20", f"out={out}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads((out / "animate.json").read_text())
    T = doc["frames"]
    assert T == 4 + 3 + 20 and doc["rest_frames"] == 7  # tiny's settle and blend frames, then the clip
    assert read_video(out / "video.mp4") == (T, (3 * 32, 32 + LABEL_HEIGHT))
    with np.load(out / "motion.npz") as m:
        assert m["rotations"].shape[:1] == (T,)
    from smaga.body import load_bvh

    assert load_bvh(out / "motion.bvh").local_rot.shape[0] == T  # the driving motion as BVH, CMU joint names
    for method in ("smad", "smad_c0", "lbs"):
        plys = sorted((out / method / "ply").glob("*.ply"))
        assert len(plys) == T
        with np.load(out / method / "trajectories.npz") as z:
            means = z["means"]
        assert means.shape[0] == T and np.isfinite(means).all()
        for k in (0, T - 1):
            v = plyfile.PlyData.read(str(plys[k]))["vertex"]
            np.testing.assert_array_equal(np.stack([v["x"], v["y"], v["z"]], 1), means[k])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["anim"]  # no temporary sibling left


def test_animate_with_ground_truth_on_a_test_pose_clip_scores_as_evaluate(built, tmp_path):
    """The test_pose clip itself as the new motion: the simulated truth is that clip's frames again, and the
    scores equal evaluate's over the same sequence."""
    import pandas as pd

    params = yaml.safe_load((built.repo / "params.yaml").read_text())
    clip, cut = params["subject"]["motion"]["test_pose"][0], params["synth"]["max_frames_per_clip"]
    out = tmp_path / "gt"
    proc = _animate(built.repo, built.env, f"motion={clip}", "methods=[smad,lbs]", "ground_truth=true",
                    f"max_frames={cut}", f"out={out}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    scores = json.loads((out / "metrics.json").read_text())["methods"]
    metrics = built.repo / "reports" / "metrics" / "skirt_long"
    for method in ("smad", "lbs"):
        rows = pd.read_csv(metrics / f"{method}.frames.csv")
        rows = rows[(rows["sequence"] == f"test_pose_{clip}") & rows["scored"]]
        assert len(rows) == scores[method]["n_images"] > 0
        assert scores[method]["psnr"] == pytest.approx(rows["psnr"].mean(), abs=0.05)
        assert scores[method]["ssim"] == pytest.approx(rows["ssim"].mean(), abs=1e-3)
        assert "garment_tracking_mm" in scores[method]
    page = (out / "index.html").read_text()
    assert 'id="metrics"' in page and "SMAD" in page and "LBS" in page


def test_animate_refuses_bad_requests_in_one_line_and_writes_nothing(built, tmp_path):
    np.savez(tmp_path / "few_joints.npz", rotations=np.zeros((10, 3, 3)), transl=np.zeros((10, 3)))
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    bvh = tmp_path / "no_legs.bvh"  # a CMU-named hierarchy without the leg chains
    bvh.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation "
                   "Xrotation Yrotation\n JOINT Spine\n {\n  OFFSET 0 5 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
                   "  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n"
                   + "0 0 0 0 0 0 0 0 0\n" * 2)
    cases = [
        (["motion=walk", "method=nope"], "no trained method 'nope'"),
        ([f"motion={bvh}"], "BVH lacks joints"),
        ([f"motion={tmp_path / 'few_joints.npz'}"], "rotations shape [10, 3, 3]"),
        (["motion=walk", f"out={blocker / 'anim'}"], "cannot write the animation there"),
    ]
    for args, message in cases:
        out = tmp_path / "out"
        proc = _animate(built.repo, built.env, *args, *([] if any(a.startswith("out=") for a in args)
                                                         else [f"out={out}"]))
        assert proc.returncode == 2, (args, proc.stderr[-2000:])
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], (args, proc.stderr[-2000:])
        assert not out.exists() and not list(tmp_path.glob(".out*")), args


def _dvc_json(repo: Path, env: dict[str, str], *args: str):
    out = sh_ok([sys.executable, "-m", "dvc", *args, "--json"], repo, env)
    return json.loads(out[min(i for i in (out.find("{"), out.find("[")) if i >= 0):].splitlines()[0])


def _declared_metrics(repo: Path) -> set[str]:
    """Every metrics file of dvc.yaml, as `dvc metrics show` names it (this repo's params interpolated)."""
    params = yaml.safe_load((repo / "params.yaml").read_text())
    subject, method = params["subject"]["name"], params["smad"]["method"]
    out = set()
    for stage in yaml.safe_load((repo / "dvc.yaml").read_text())["stages"].values():
        for item in params["evaluate"]["methods"] if "foreach" in stage else [None]:
            for entry in (stage.get("do", stage)).get("metrics", []):
                path = next(iter(entry)) if isinstance(entry, dict) else entry
                path = path.replace("${paths.root}/", "").replace("${subject.name}", subject)
                out.add(path.replace("${smad.method}", method).replace("${item}", str(item)))
    return out


def test_dvc_metrics_show_lists_every_stage_and_a_fresh_clone_shows_the_committed_numbers(tiny_repo, tmp_path):
    repo, env = tiny_repo
    shown = _dvc_json(repo, env, "metrics", "show")[""]["data"]
    declared = _declared_metrics(repo)
    stages = {p.split("/")[2] for p in declared if p.startswith("reports/stages/")}
    assert stages == {"prepare", "template", "nerf4d", "graph", "smad", "smad_c0", "lbs"}
    # the ablation and preset pipelines' metrics are listed too (DVC reads every dvc.yaml); they have not run here
    assert declared <= set(shown) and all(shown[p].get("data") for p in declared), declared - set(shown)
    shown = {p: shown[p] for p in declared}
    assert shown["reports/headline.json"]["data"]["headline"]["smad"]["psnr"] > 10
    # committed to git (small JSON), the numbers reach a clone that has run nothing and has no DVC cache
    sh_ok(["git", "add", "-A"], repo, env)
    sh_ok(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "run"], repo, env)
    sh_ok(["git", "clone", "-q", str(repo), str(tmp_path / "clone")], tmp_path, env)
    assert not (tmp_path / "clone" / "models").exists()
    cloned = _dvc_json(tmp_path / "clone", env, "metrics", "show")[""]["data"]
    assert {p: cloned.get(p) for p in declared} == shown


def test_dvc_plots_show_draws_the_training_losses_and_per_frame_psnr_with_no_network(built, tmp_path):
    from tests.helpers import chromium

    env, template, page = built.env, tmp_path / "template.html", tmp_path / "plots"
    sh_ok([sys.executable, "-m", "smaga.report.dvc_plots", str(template)], built.repo, env)
    sh_ok([sys.executable, "-m", "dvc", "plots", "show", "--html-template", str(template), "-o", str(page)],
          built.repo, env)
    html = (page / "index.html").read_text()
    assert "cdn.jsdelivr" not in html and "http://" not in html.split("<script>")[0]
    for title in ("test_pose PSNR per scored frame", "photometric training loss"):
        assert title in html
    for stage in ("nerf4d", "smad", "smad_c0", "lbs"):
        assert f"reports/stages/{stage}/skirt_long/dvclive/plots/metrics" in html, stage
    dom = chromium("--virtual-time-budget=20000", "--dump-dom", (page / "index.html").as_uri(),
                   profile=tmp_path / "profile").stdout
    embeds = dom.count('class="vega-embed')
    # every plot drawn by Vega in the page (an SVG of marks each), none left an empty box
    assert embeds >= 8 and dom.count('class="marks"') == embeds, (embeds, dom.count('class="marks"'))


def test_dvc_exp_run_with_a_changed_setting_lists_both_runs_headlines(tiny_repo):
    repo, env = tiny_repo
    sh_ok(["git", "add", "-A"], repo, env)
    sh_ok(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "run"], repo, env)
    # DVC composes params.yaml from conf/ with the -S overrides (.dvc/config's hydra section): name the profile
    out = sh_ok([sys.executable, "-m", "dvc", "exp", "run", "-S", "profile=tiny", "-S", "smad.tau_v=3", "-n", "tau3"],
                repo, env)
    # C0 reads the smad group too (its own file overrides tau_v): DVC reruns it, to the same renders, so its
    # evaluation stays cached
    assert stages_ran(out) == {"train_smad", "train_c0", "evaluate@smad", "report"}, out[-2000:]
    rows = _dvc_json(repo, env, "exp", "show")
    base = next(r for r in rows if r["rev"] != "workspace")
    runs = [base] + [e["revs"][0] for e in base["experiments"] or []]
    assert [r["name"] for r in runs[1:]] == ["tau3"]
    taus, psnrs = [], []
    for r in runs:
        data = r["data"]
        taus.append(data["params"]["params.yaml"]["data"]["smad"]["tau_v"])
        psnrs.append(data["metrics"]["reports/headline.json"]["data"]["headline"]["smad"]["psnr"])
    assert taus[1] == 3 and taus[0] != 3 and all(p > 10 for p in psnrs)
