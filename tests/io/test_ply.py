"""3DGS .ply round trip and malformed files."""

from __future__ import annotations

import numpy as np
import pytest

from smaga.errors import SmagaError
from smaga.io.ply import GaussianPly, read_ply, write_ply


def _gaussians(n: int = 7, rest: int = 15, seed: int = 0) -> GaussianPly:
    r = np.random.default_rng(seed)
    return GaussianPly(
        means=r.normal(size=(n, 3)), sh_dc=r.normal(size=(n, 3)), sh_rest=r.normal(size=(n, rest, 3)),
        opacity_logits=r.normal(size=n), log_scales=r.normal(size=(n, 3)), quats=r.normal(size=(n, 4)),
    )  # fmt: skip


@pytest.mark.parametrize("rest", [0, 15])
def test_round_trip(tmp_path, rest):
    g = _gaussians(rest=rest)
    write_ply(tmp_path / "g.ply", g)
    back = read_ply(tmp_path / "g.ply")
    for name in ("means", "sh_dc", "sh_rest", "opacity_logits", "log_scales", "quats"):
        np.testing.assert_array_equal(getattr(back, name), getattr(g, name).astype(np.float32), err_msg=name)


def test_standard_layout(tmp_path):
    g = _gaussians(n=2, rest=3)
    write_ply(tmp_path / "g.ply", g)
    raw = (tmp_path / "g.ply").read_bytes()
    header = raw[: raw.index(b"end_header\n")].decode().splitlines()
    names = [line.split()[-1] for line in header if line.startswith("property float")]
    assert header[:3] == ["ply", "format binary_little_endian 1.0", "element vertex 2"]
    assert names == ["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"] + [
        f"f_rest_{i}" for i in range(9)] + ["opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2",
                                           "rot_3"]  # fmt: skip
    data = np.frombuffer(raw[raw.index(b"end_header\n") + 11 :], "<f4").reshape(2, -1)
    # f_rest is channel-major: f_rest_0..2 are the three red coefficients of band 1
    np.testing.assert_array_equal(data[0, 9:12], g.sh_rest[0, :, 0])


@pytest.mark.parametrize(
    "mutate,message",
    [
        (lambda b: b.replace(b"binary_little_endian", b"ascii"), "format"),
        (lambda b: b[:-4], "bytes of vertex data"),
        (lambda b: b.replace(b"property float opacity\n", b""), "missing properties"),
        (lambda b: b.replace(b"ply\n", b"plx\n", 1), "not a PLY"),
        (lambda b: b.replace(b"property float x\n", b"property list uchar int x\n"), "unsupported property"),
    ],
)
def test_malformed_files_raise(tmp_path, mutate, message):
    write_ply(tmp_path / "g.ply", _gaussians())
    bad = tmp_path / "bad.ply"
    bad.write_bytes(mutate((tmp_path / "g.ply").read_bytes()))
    with pytest.raises(SmagaError, match=message) as err:
        read_ply(bad)
    assert str(bad) in str(err.value)
