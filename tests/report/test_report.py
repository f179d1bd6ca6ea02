"""`smaga report` end to end: a self-contained page, checked as text and in headless Chromium."""

import re
import shutil

import numpy as np
import pytest

from smaga.stages import run_stage
from smaga.errors import SmagaError
from tests.helpers import CHROMIUM, chromium
from tests.helpers.eval_workspace import STANDARD, config, make_workspace

# scheme-relative too; `:` is not in the base64 alphabet, so inlined images cannot match by chance
EXTERNAL = re.compile(r"(?:https?|ftp|wss?)://|(?:src|href)\s*=\s*[\"']?//", re.I)
SPLITS = ("train", "test_pose", "test_view", "ood")


@pytest.fixture(scope="module")
def page(ball_subject, tmp_path_factory):
    root = make_workspace(ball_subject, tmp_path_factory.mktemp("ws"), STANDARD)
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
    assert len(re.findall(r"<img[^>]*src=\"data:image/", dom)) == 2 + 4 + 1
    shot = tmp_path / "report.png"
    chromium(f"--screenshot={shot}", "--window-size=1280,1600", "--hide-scrollbars", url, profile=tmp_path / "p2")
    img = np.asarray(Image.open(shot).convert("RGB"))
    assert img.shape == (1600, 1280, 3)
    # a blank page is one colour; the tables, plots and frames give many
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50
    shutil.copy(shot, page.parent / "screenshot.png")  # for a person to look at after a failure
