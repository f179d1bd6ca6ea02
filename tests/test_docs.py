"""The documentation as a user meets it: every page reachable from the README, every link resolving, every
experiment record complete and pointing at a commit of this repository, and the project naming only itself
(commits and records, never a unit of work that maps to neither)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from tests.helpers import REPO

DOCS = REPO / "docs"
RECORDS = DOCS / "experiments"
LINK = re.compile(r"\]\(([^)\s]+)\)")
SECTIONS = ("## Question", "## Config", "## Commit", "## Result", "## Verdict")
WORD = "sess" + "ion"  # spelt apart, so this file passes its own check
REFERENCE_BUDGET = 120_000  # bytes of docs/ outside the experiment records: references, not logs


def links(page: Path) -> list[str]:
    """Relative link targets of a markdown page, anchors dropped."""
    return [t.split("#")[0] for t in LINK.findall(page.read_text()) if not re.match(r"[a-z]+:", t) and t[0] != "#"]


def test_every_doc_is_linked_from_the_readme():
    linked = {(REPO / t).resolve() for t in links(REPO / "README.md")}
    pages = [*DOCS.glob("*.md"), RECORDS / "README.md"]
    assert [p.relative_to(REPO).as_posix() for p in pages if p.resolve() not in linked] == []


def test_every_record_is_indexed():
    linked = {(RECORDS / t).resolve() for t in links(RECORDS / "README.md")}
    assert [p.name for p in RECORDS.glob("*.md") if p.name != "README.md" and p.resolve() not in linked] == []


@pytest.mark.parametrize("page", [REPO / "README.md", *sorted(DOCS.rglob("*.md"))], ids=lambda p: p.name)
def test_links_resolve(page):
    assert [t for t in links(page) if not (page.parent / t).exists()] == [], page


def test_reference_pages_stay_references():
    size = sum(p.stat().st_size for p in DOCS.rglob("*") if p.is_file() and RECORDS not in p.parents)
    assert size <= REFERENCE_BUDGET, f"docs/ outside docs/experiments/ is {size} bytes"


@pytest.mark.parametrize("record", sorted(p for p in RECORDS.glob("*.md") if p.name != "README.md"),
                         ids=lambda p: p.stem)
def test_a_record_has_its_sections_and_a_real_commit(record):
    text = record.read_text()
    assert [s for s in SECTIONS if s not in text] == [], record.name
    commit = text.split("## Commit", 1)[1].split("\n## ", 1)[0]
    shas = re.findall(r"`([0-9a-f]{7,40})`", commit)
    assert shas, f"{record.name}: no commit hash under ## Commit"
    for sha in shas:
        ok = subprocess.run(["git", "cat-file", "-e", f"{sha}^{{commit}}"], cwd=REPO, capture_output=True)
        assert ok.returncode == 0, f"{record.name}: {sha} is not a commit of this repository"


def test_the_project_cites_commits_and_records_only():
    """The word for a unit of work names no commit, tag or record: it appears in no file users read."""
    found = subprocess.run(["git", "grep", "-I", "-i", "-n", "-w", WORD, "--", "README.md", "docs", "src",
                            "tests", "conf"], cwd=REPO, capture_output=True, text=True)
    untracked = subprocess.run(["git", "ls-files", "--others", "--exclude-standard", "--", "README.md", "docs", "src",
                                "tests", "conf"], cwd=REPO, capture_output=True, text=True).stdout.split()
    loose = [f for f in untracked if re.search(rf"\b{WORD}\b", (REPO / f).read_text(errors="ignore"), re.I)]
    assert found.stdout == "" and loose == [], found.stdout + "\n".join(loose)


def _headings(page: Path) -> list[str]:
    return [line.lstrip("#").strip().lower() for line in page.read_text().splitlines() if line.startswith("#")]


def test_the_sections_the_code_cites_exist():
    """`docs/x.md, "Section"` in a comment or docstring of src/ or conf/ names a heading of that page."""
    missing = []
    for f in [*(REPO / "src").rglob("*.py"), *(REPO / "conf").rglob("*.yaml")]:
        text = re.sub(r"\s+", " ", re.sub(r"\n\s*#\s*", " ", f.read_text()))  # comments joined across lines
        for doc, section in re.findall(r"(docs/[\w/.-]+\.md),? \(?\"([^\"]+?)\"", text):
            page = REPO / doc
            if not page.is_file() or not any(h.startswith(section.lower()) or section.lower() in h
                                              for h in _headings(page)):
                missing.append(f"{f.relative_to(REPO)}: {doc}, \"{section}\"")
    assert missing == [], "\n".join(missing)


def test_the_records_the_code_cites_exist():
    cited = {m for f in [*(REPO / "src").rglob("*.py"), *(REPO / "conf").rglob("*.yaml")]
             for m in re.findall(r"docs/experiments/[\w.-]+\.md", f.read_text())}
    assert sorted(c for c in cited if not (REPO / c).is_file()) == []
