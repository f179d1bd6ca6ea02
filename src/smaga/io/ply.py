"""The standard 3D Gaussian splatting `.ply` (as written by the INRIA code, read by every 3DGS viewer).

One `vertex` element, binary little endian, float32 properties in this order:
x y z | nx ny nz (zeros) | f_dc_0..2 | f_rest_0..3(K-1)-1 | opacity | scale_0..2 | rot_0..3
Values are stored raw, as the viewers expect: opacity as a logit, scales as logs, rot as w x y z (not
normalised), f_dc the degree-0 SH coefficient per channel, f_rest channel-major (all coefficients of R, then
G, then B). Reading tolerates extra float properties and any property order.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from smaga.errors import SmagaError
from smaga.io.atomic import atomic_file


@dataclass
class GaussianPly:
    """The arrays of a 3DGS .ply, float32 numpy."""

    means: np.ndarray  # [N, 3] metres
    sh_dc: np.ndarray  # [N, 3] f_dc
    sh_rest: np.ndarray  # [N, K-1, 3] higher SH bands, K-1 = 0, 3, 8 or 15
    opacity_logits: np.ndarray  # [N]
    log_scales: np.ndarray  # [N, 3]
    quats: np.ndarray  # [N, 4] w x y z

    def __post_init__(self) -> None:
        n = self.means.shape[0]
        expected = {"means": (n, 3), "sh_dc": (n, 3), "opacity_logits": (n,), "log_scales": (n, 3),
                    "quats": (n, 4)}  # fmt: skip
        for name, shape in expected.items():
            setattr(self, name, np.ascontiguousarray(getattr(self, name), dtype=np.float32))
            assert getattr(self, name).shape == shape, f"{name}: shape {getattr(self, name).shape}, expected {shape}"
        self.sh_rest = np.ascontiguousarray(self.sh_rest, dtype=np.float32).reshape(n, -1, 3)

    def property_names(self) -> list[str]:
        rest = self.sh_rest.shape[1] * 3
        return (["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"]
                + [f"f_rest_{i}" for i in range(rest)] + ["opacity", "scale_0", "scale_1", "scale_2"]
                + [f"rot_{i}" for i in range(4)])  # fmt: skip


def write_ply(path: str | Path, gaussians: GaussianPly) -> None:
    """Write `gaussians` to `path` atomically (binary little endian, float32)."""
    g = gaussians
    n = g.means.shape[0]
    rest = g.sh_rest.transpose(0, 2, 1).reshape(n, -1)  # channel-major, like the INRIA exporter
    data = np.concatenate(
        [g.means, np.zeros((n, 3), np.float32), g.sh_dc, rest, g.opacity_logits[:, None], g.log_scales, g.quats],
        axis=1,
    ).astype("<f4")
    names = g.property_names()
    assert data.shape == (n, len(names)), (data.shape, len(names))
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {n}"]
    header += [f"property float {name}" for name in names] + ["end_header"]
    with atomic_file(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(("\n".join(header) + "\n").encode("ascii"))
            f.write(data.tobytes())


_FLOAT_TYPES = {"float", "float32"}


def read_ply(path: str | Path) -> GaussianPly:
    """Read a 3DGS `.ply`; raises SmagaError naming the file and the problem when it is malformed."""
    path = Path(path)
    if not path.is_file():
        raise SmagaError(f"{path}: no such file")
    raw = path.read_bytes()
    end = raw.find(b"end_header\n")
    if not raw.startswith(b"ply\n") or end < 0:
        raise SmagaError(f"{path}: not a PLY file (missing 'ply' magic or 'end_header')")
    lines = raw[:end].decode("ascii", errors="replace").splitlines()[1:]
    body = raw[end + len(b"end_header\n") :]
    n, names, element = None, [], None
    for line in lines:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            if words[1:] != ["binary_little_endian", "1.0"]:
                raise SmagaError(f"{path}: format '{' '.join(words[1:])}', expected binary_little_endian 1.0")
        elif words[0] == "element":
            element = words[1]
            if element != "vertex":
                raise SmagaError(f"{path}: unexpected element '{element}' (a 3DGS file has only 'vertex')")
            if len(words) != 3 or not words[2].isdigit():
                raise SmagaError(f"{path}: bad element line '{line}' (expected 'element vertex COUNT')")
            n = int(words[2])
        elif words[0] == "property":
            if element != "vertex" or len(words) != 3 or words[1] not in _FLOAT_TYPES:
                raise SmagaError(f"{path}: unsupported property line '{line}' (expected 'property float NAME')")
            names.append(words[2])
        else:
            raise SmagaError(f"{path}: unexpected header line '{line}'")
    if n is None:
        raise SmagaError(f"{path}: no 'element vertex' in the header")
    required = ["x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1", "scale_2",
                "rot_0", "rot_1", "rot_2", "rot_3"]  # fmt: skip
    missing = [name for name in required if name not in names]
    if missing:
        raise SmagaError(f"{path}: missing properties {missing}")
    n_rest = sum(name.startswith("f_rest_") for name in names)
    if n_rest % 3 or any(f"f_rest_{i}" not in names for i in range(n_rest)):
        raise SmagaError(f"{path}: f_rest_* must be f_rest_0..f_rest_{{3m-1}}, got {n_rest} of them")
    expected = n * len(names) * 4
    if len(body) != expected:
        raise SmagaError(f"{path}: {len(body)} bytes of vertex data, expected {expected} ({n} x {len(names)} floats)")
    data = np.frombuffer(body, dtype="<f4").reshape(n, len(names))
    col = {name: i for i, name in enumerate(names)}

    def take(*keys: str) -> np.ndarray:
        return data[:, [col[k] for k in keys]].astype(np.float32)

    rest = take(*[f"f_rest_{i}" for i in range(n_rest)]).reshape(n, 3, n_rest // 3).transpose(0, 2, 1)
    return GaussianPly(
        means=take("x", "y", "z"),
        sh_dc=take("f_dc_0", "f_dc_1", "f_dc_2"),
        sh_rest=rest,
        opacity_logits=take("opacity")[:, 0],
        log_scales=take("scale_0", "scale_1", "scale_2"),
        quats=take("rot_0", "rot_1", "rot_2", "rot_3"),
    )
