"""The sRGB transfer curves of the mesh rasterizer against IEC 61966-2-1's closed form and published values."""

from __future__ import annotations

import math

import numpy as np

from smaga.scene import linear_to_srgb, srgb_to_linear


def _decode(v: float) -> float:
    """IEC 61966-2-1, written out independently of the code under test."""
    return v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4


def _encode(x: float) -> float:
    return 12.92 * x if x <= 0.0031308 else 1.055 * x ** (1 / 2.4) - 0.055


SRGB = [0.0, 0.01, 0.04, 0.2, 0.5, 0.735, 1.0]  # both branches of the curve


def test_decode_matches_the_closed_form():
    got = srgb_to_linear(np.array(SRGB))
    np.testing.assert_allclose(got, [_decode(v) for v in SRGB], rtol=1e-12, atol=0)
    # a published value: mid-grey 0.5 sRGB is 21.4 % linear light
    assert math.isclose(float(srgb_to_linear(np.array([0.5]))[0]), 0.214041, abs_tol=1e-6)


def test_encode_matches_the_closed_form_and_inverts_decode():
    lin = [_decode(v) for v in SRGB] + [0.001, 0.18]
    got = linear_to_srgb(np.array(lin))
    np.testing.assert_allclose(got, [_encode(x) for x in lin], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got[: len(SRGB)], SRGB, atol=1e-12)


def test_out_of_range_values_are_clipped_and_shapes_kept():
    x = np.array([[-0.5, 1.5, 0.25]])
    for curve in (srgb_to_linear, linear_to_srgb):
        out = curve(x)
        assert out.shape == x.shape
        np.testing.assert_allclose(out[0, :2], [0.0, 1.0])
