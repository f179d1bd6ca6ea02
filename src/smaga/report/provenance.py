"""Which code and which parameters made the report: a line shown in the page header and under each figure.

The commit is `git rev-parse --short HEAD` of the repository holding `paths.root` ("no git" outside one), marked
"+dirty" when src/ differs from it. Only src/ counts: the pipeline itself rewrites dvc.lock and the committed
reports while it runs, so counting them would make two runs at one commit disagree.
The parameters are the sha256 of the run's config as params.yaml text (`smaga.config.to_yaml`): for the main
pipeline the first 12 hex digits of `sha256sum params.yaml`.
"""

from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path

from smaga.config import SmagaConfig, to_yaml

NO_GIT = "no git"


def _git(root: Path, *args: str) -> str | None:
    """stdout of `git <args>` run in `root`, None when git is missing or fails (not a repository)."""
    try:
        out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def git_commit(root: Path) -> str:
    """The short commit of the repository holding `root`, "+dirty" when src/ has changes; NO_GIT outside one."""
    commit = _git(root, "rev-parse", "--short", "HEAD")
    if not commit:
        return NO_GIT
    status = _git(root, "status", "--porcelain", "--", ":/src")
    return commit + ("+dirty" if status else "")


def params_hash(cfg: SmagaConfig) -> str:
    """The first 12 hex digits of the sha256 of the config's params.yaml text."""
    return hashlib.sha256(to_yaml(cfg).encode("utf-8")).hexdigest()[:12]


def provenance(cfg: SmagaConfig) -> str:
    """"commit <c> · params.yaml sha256 <h>" of this run."""
    return f"commit {git_commit(Path(cfg.paths.root))} · params.yaml sha256 {params_hash(cfg)}"
