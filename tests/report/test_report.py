"""`smaga report` end to end: a self-contained page, checked as text and in headless Chromium.

The workspace has training logs of nerf4d, smad and lbs (lbs logging `l1`, as train-lbs does) but none of
smad_c0, and canonical Gaussians whose pgi_metrics.json lacks the NeRF's IoU (NaN).
"""

import re
import shutil

import numpy as np
import pytest

from smaga.stages import run_stage
from smaga.errors import SmagaError
from tests.helpers import CHROMIUM, chromium
from tests.helpers.eval_workspace import STANDARD, config, make_workspace, write_canonical, write_training_log

# scheme-relative too; `:` is not in the base64 alphabet, so inlined images cannot match by chance
EXTERNAL = re.compile(r"(?:https?|ftp|wss?)://|(?:src|href)\s*=\s*[\"']?//", re.I)
SPLITS = ("train", "test_pose", "test_view", "ood")
TRAINING_LOGS = {"nerf4d": ("total", "rgb", "psnr"), "smad": ("total", "rgb", "window"), "lbs": ("l1", "gaussians")}
# every figure: motion and garment plots, 4 stills, the animation, 2 videos, 3 training curves, PGI, turntable
FIGURES = 2 + 4 + 1 + 2 + len(TRAINING_LOGS) + 1 + 1


@pytest.fixture(scope="module")
def page(ball_subject, tmp_path_factory):
    root = make_workspace(ball_subject, tmp_path_factory.mktemp("ws"), STANDARD)
    for stage, losses in TRAINING_LOGS.items():
        write_training_log(root, stage, losses)
    write_canonical(root)
    run_stage("evaluate", config(root))
    run_stage("report", config(root))
    return root / "reports" / "index.html"


def test_page_is_self_contained(page):
    html = page.read_text()
    assert not EXTERNAL.search(html), EXTERNAL.search(html)
    srcs = re.findall(r'<img[^>]*\ssrc="([^"]+)"', html)
    assert srcs and all(s.startswith("data:image/") for s in srcs)
    assert "<script" not in html and "<link" not in html  # nothing else to fetch


def test_page_shows_tables_plots_and_frames(page):
    html = page.read_text()
    for split in SPLITS:
        assert f'data-split="{split}"' in html
    assert html.count('class="plot"') == 2  # motion and garment error (the ball has gt/)
    assert html.count('class="still"') == 4 and html.count('class="anim"') == 1
    assert "data:image/gif;base64," in html
    assert "27.89" in html and "26.51" in html  # the paper's test / OOD PSNR beside ours
    assert "ablations/index.html" not in html


def test_test_pose_and_ood_play_whole_as_inline_videos(page, tmp_path):
    """Every frame of each split, ground truth | each method, an H.264 mp4 inlined in the page."""
    import base64

    from smaga.io.subject import PreparedSubject
    from smaga.io.video import LABEL_HEIGHT, read_video

    html = page.read_text()
    videos = re.findall(r'<video class="split-video" data-split="([a-z_]+)"[^>]*src="data:video/mp4;base64,([^"]+)"',
                        html)
    assert [s for s, _ in videos] == ["test_pose", "ood"]
    splits = PreparedSubject(page.parents[1] / "data" / "prepared" / "ball").splits()
    for split, b64 in videos:
        path = tmp_path / f"{split}.mp4"
        path.write_bytes(base64.b64decode(b64))
        n, (w, h) = read_video(path)
        assert (n, w, h) == (len(splits[split].frames), 24 * (1 + len(STANDARD)), 24 + LABEL_HEIGHT)


def test_report_is_deterministic(page):
    first = page.read_bytes()
    run_stage("report", config(page.parents[1]))
    assert page.read_bytes() == first


def test_ablations_are_linked_when_present(page):
    root = page.parents[1]
    (root / "reports" / "ablations").mkdir()
    (root / "reports" / "ablations" / "index.html").write_text("<html></html>")
    try:
        run_stage("report", config(root))
        assert 'href="ablations/index.html"' in page.read_text()
    finally:
        shutil.rmtree(root / "reports" / "ablations")
        run_stage("report", config(root))


def test_missing_metrics_name_the_file(ball_subject, tmp_path):
    root = make_workspace(ball_subject, tmp_path, STANDARD)
    with pytest.raises(SmagaError, match=r"metrics/ball/smad.json: missing"):
        run_stage("report", config(root))
    assert not (root / "reports" / "index.html").exists()


def test_page_renders_in_headlesschromium(page, tmp_path):
    from PIL import Image

    # never skipped: `make setup` installs Debian's chromium, so a missing browser is a set-up failure
    assert CHROMIUM is not None, "chromium not installed: run `make browser`"
    url = page.resolve().as_uri()
    dom = chromium("--dump-dom", url, profile=tmp_path / "p1").stdout
    assert len(re.findall(r'<table class="metrics"', dom)) == len(SPLITS)
    assert len(re.findall(r"<img[^>]*src=\"data:image/", dom)) == 2 + 4 + 1 + len(TRAINING_LOGS) + 1 + 1
    shot = tmp_path / "report.png"
    chromium(f"--screenshot={shot}", "--window-size=1280,1600", "--hide-scrollbars", url, profile=tmp_path / "p2")
    img = np.asarray(Image.open(shot).convert("RGB"))
    assert img.shape == (1600, 1280, 3)
    # a blank page is one colour; the tables, plots and frames give many
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50
    shutil.copy(shot, page.parent / "screenshot.png")  # for a person to look at after a failure


def test_training_curves_one_figure_per_logged_stage(page):
    html = page.read_text()
    for stage in TRAINING_LOGS:
        assert re.search(rf'<figure class="training" data-stage="{stage}"><img class="training-plot"', html), stage
    assert html.count('class="training-plot"') == len(TRAINING_LOGS)
    absent = re.findall(r'<p class="absent training-absent" data-stage="(\w+)">(.*?)</p>', html, re.S)
    assert [(stage, " ".join(text.split())) for stage, text in absent] == [
        ("smad_c0", "smad_c0: absent (no training log at <code>reports/stages/smad_c0/ball/dvclive</code>)")]


def test_pgi_scores_and_the_missing_iou(page):
    html = page.read_text()
    assert html.count('class="pgi-plot"') == 1
    absent = re.search(r'<p class="absent" id="pgi-absent-ball">(.*?)</p>', html, re.S)
    assert absent and " ".join(absent.group(1).split()) == (
        "absent from <code>data/canonical/ball</code> (missing or NaN): 4D NeRF silhouette IoU")


def test_turntable_turns_the_canonical_gaussians(page):
    """An animated GIF of 24 views; the ring's marker moves, so consecutive views differ but all show it."""
    import base64
    import io

    from PIL import Image, ImageSequence

    uri = re.search(r'<img class="turntable" alt="[^"]*" src="data:image/gif;base64,([^"]+)"', page.read_text())
    assert uri
    frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(Image.open(io.BytesIO(
        base64.b64decode(uri.group(1)))))]
    assert len(frames) == 24 and frames[0].shape == (128, 128, 3)
    green = [((f[..., 1] > 120) & (f[..., 0] < 80) & (f[..., 2] < 80)).sum() for f in frames]
    assert min(green) > 0  # the marker is above the ring: no view hides it
    assert all(np.abs(a.astype(int) - b).sum() > 0 for a, b in zip(frames, frames[1:]))


def test_provenance_heads_the_page_and_captions_every_figure(page):
    import hashlib

    from smaga.config import to_yaml

    html = page.read_text()
    digest = hashlib.sha256(to_yaml(config(page.parents[1])).encode()).hexdigest()[:12]
    line = f"commit no git · params.yaml sha256 {digest}"  # the tmp workspace is no git repository
    assert f'<p id="provenance" class="note">Made from {line}.</p>' in html
    assert html.count(f'<figcaption class="provenance">{line}</figcaption>') == FIGURES
    assert html.count("<figure") == FIGURES


def test_no_training_and_no_canonical_shows_them_absent(ball_subject, tmp_path):
    """An evaluation without trained stages (an extracted capture): every stage and PGI absent, no error."""
    root = make_workspace(ball_subject, tmp_path, STANDARD)
    run_stage("evaluate", config(root))
    run_stage("report", config(root))
    html = (root / "reports" / "index.html").read_text()
    assert html.count('class="absent training-absent"') == 4 and 'class="training-plot"' not in html
    assert "(run `smaga distill`): pgi_metrics.json" in html and 'class="turntable"' not in html
    assert 'id="turntable-absent-ball"' in html


def test_a_malformed_log_names_the_file(page, tmp_path):
    root = shutil.copytree(page.parents[1], tmp_path / "ws")
    (root / "reports" / "index.html").unlink()
    bad = root / "reports" / "stages" / "smad" / "ball" / "dvclive" / "plots" / "metrics" / "train" / "rgb.tsv"
    bad.write_text("step\tloss\n0\t1.0\n")
    with pytest.raises(SmagaError, match=r"train/rgb.tsv: no column 'rgb' \(header: step, loss\)"):
        run_stage("report", config(root))
    assert not (root / "reports" / "index.html").exists()


def test_new_figures_decode_in_headless_chromium(page, tmp_path):
    """The page with a script appended that lists every image's natural size (the page itself has none)."""
    probe = tmp_path / "probe.html"
    script = ("<script>window.addEventListener('load', () => { const p = document.createElement('pre');"
              " p.id = 'sizes'; p.textContent = [...document.images].map(i => i.className + ' ' +"
              " i.naturalWidth + 'x' + i.naturalHeight).join(';'); document.body.appendChild(p); });</script>")
    probe.write_text(page.read_text().replace("</body>", script + "</body>"))
    dom = chromium("--dump-dom", "--virtual-time-budget=10000", probe.resolve().as_uri(), profile=tmp_path / "p").stdout
    sizes = re.search(r'<pre id="sizes">([^<]*)</pre>', dom)
    assert sizes, dom[-2000:]
    found = [entry.split(" ") for entry in sizes.group(1).split(";")]
    new = [(cls, size) for cls, size in found if cls in ("training-plot", "pgi-plot", "turntable")]
    assert [c for c, _ in new] == ["training-plot"] * len(TRAINING_LOGS) + ["pgi-plot", "turntable"]
    assert dict(new)["turntable"] == "128x128"
    assert all(int(w) > 0 and int(h) > 0 for _, size in found for w, h in [size.split("x")])
