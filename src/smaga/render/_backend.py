"""Lazy loading of the C++ CPU rasterizer and detection of the gsplat CUDA path.

Nothing here runs at `import smaga` or `import smaga.render`: the extension is JIT-compiled
(`torch.utils.cpp_extension.load`) on the first render that needs it, into `<repo>/build/torch_extensions/`
(or torch's default cache when smaga is not an editable checkout), under an exclusive file lock so that
parallel processes (pytest-xdist, DVC stages, the benchmark's children) never build into the same folder at
once. Later processes find the cached build and only import it (about a second).
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import importlib.util
import warnings
from pathlib import Path
from types import ModuleType
from typing import Iterator

from smaga.errors import SmagaError

EXT_NAME = "smaga_render_cpu"
CSRC = Path(__file__).resolve().parent / "csrc"
SOURCES = ("ext.cpp", "binning.cpp", "forward.cpp", "backward.cpp", "zbuffer.cpp")
# -ffp-contract=off: no fused multiply-add, so every expression rounds exactly like the torch oracle's.
# -fopenmp: at::parallel_for is inlined from ATen's headers, where torch's OpenMP backend is a `#pragma omp
# parallel`; compiled without the flag the pragma is dropped and every tile runs on one thread.
CFLAGS = ("-O3", "-ffp-contract=off", "-fopenmp")


class BackendError(SmagaError):
    """The requested rasterizer backend cannot run here (no compiler, no CUDA, no gsplat)."""


def build_dir() -> Path:
    """Where the JIT build lives: `<repo>/build/torch_extensions/<EXT_NAME>` in a checkout."""
    repo = CSRC.parents[3]
    if (repo / "pyproject.toml").is_file():
        return repo / "build" / "torch_extensions" / EXT_NAME
    from torch.utils.cpp_extension import _get_build_directory

    return Path(_get_build_directory(EXT_NAME, verbose=False))


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


@functools.lru_cache(maxsize=None)
def load_cpp() -> ModuleType:
    """Build (first time) or import the C++ extension; raises BackendError with the compiler's complaint."""
    from torch.utils.cpp_extension import load

    folder = build_dir()
    folder.mkdir(parents=True, exist_ok=True)
    try:
        with _locked(folder.with_suffix(".lock")):
            # torch's own baton file outlives a build that was killed; under our flock (which the OS releases
            # when its holder dies) no other build can be running, so a baton left here is stale
            (folder / "lock").unlink(missing_ok=True)
            return load(
                name=EXT_NAME,
                sources=[str(CSRC / s) for s in SOURCES],
                extra_cflags=list(CFLAGS),
                extra_ldflags=["-fopenmp"],
                build_directory=str(folder),
                verbose=False,
            )
    except Exception as err:  # compiler missing, headers missing, build error: all mean "no C++ backend"
        lines = [ln for ln in str(err).splitlines() if ln.strip()]
        raise BackendError(f"{CSRC}: building the C++ rasterizer failed: {lines[-1] if lines else err!r}") from err


@functools.lru_cache(maxsize=None)
def cpp_or_none() -> ModuleType | None:
    """The C++ extension, or None after one clear warning (backend=auto then falls back to pure torch)."""
    try:
        return load_cpp()
    except BackendError as err:
        warnings.warn(f"{err}; falling back to the slow pure-torch rasterizer (set render.backend=torch to "
                      "silence this)", RuntimeWarning, stacklevel=3)
        return None


def gsplat_available() -> bool:
    """gsplat importable (its CUDA kernels compile on first use, on a CUDA device only)."""
    return importlib.util.find_spec("gsplat") is not None
