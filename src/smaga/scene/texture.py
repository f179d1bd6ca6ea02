"""Procedural UV textures of the synthetic subject, plus the sRGB transfer functions of the rasterizer.

A plain-coloured garment would let a photometric loss ignore how the cloth slides and folds (only its
silhouette would change); a high-contrast pattern in UV makes every tangential motion of the cloth visible.
The edges of the pattern are smoothed over a small fraction of a period, so the texture itself does not alias
at benchmark resolutions (the rasterizer's supersampling handles what is left).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smaga.errors import SmagaError

KINDS = ("solid", "stripes", "checker")


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """[..., C] sRGB in [0, 1] -> linear light (IEC 61966-2-1, colour-science's sRGB EOTF)."""
    import colour  # imported on first use: it takes over a second to import

    return colour.models.eotf_sRGB(np.clip(c, 0.0, 1.0))


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    """[..., C] linear light in [0, 1] -> sRGB (IEC 61966-2-1, colour-science's inverse sRGB EOTF)."""
    import colour

    return colour.models.eotf_inverse_sRGB(np.clip(c, 0.0, 1.0))


def _soft_square(x: np.ndarray, softness: float) -> np.ndarray:
    """A square wave of period 1 in [0, 1] whose two edges ramp linearly over `softness` of a period."""
    f = x - np.floor(x)
    if softness <= 0.0:
        return (f < 0.5).astype(np.float64)
    # Distance to the nearest edge (at f = 0 and f = 0.5), signed so the wave is 1 on [0, 0.5).
    d = np.minimum(f, 0.5 - f)
    d = np.where(f < 0.5, d, -np.minimum(f - 0.5, 1.0 - f))
    return np.clip(0.5 + d / softness, 0.0, 1.0)


@dataclass(frozen=True)
class Texture:
    """A procedural texture in UV space.

    kind: "solid" (color_a everywhere), "stripes" (bands of color_a / color_b across direction
        `angle_deg`), or "checker" (squares of color_a / color_b).
    color_a, color_b: sRGB albedo in [0, 1].
    frequency: pattern periods per unit of UV.
    angle_deg: stripe direction in UV (0 = bands of constant u, i.e. vertical stripes when u runs around
        the garment).
    softness: edge ramp width as a fraction of a period (0 = hard edges).
    """

    kind: str = "stripes"
    color_a: tuple[float, float, float] = (0.80, 0.20, 0.15)
    color_b: tuple[float, float, float] = (0.95, 0.85, 0.55)
    frequency: float = 8.0
    angle_deg: float = 0.0
    softness: float = 0.08

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise SmagaError(f"texture kind {self.kind!r}: expected one of {KINDS}")
        for name in ("color_a", "color_b"):
            c = np.asarray(getattr(self, name), np.float64)
            if c.shape != (3,) or not ((c >= 0) & (c <= 1)).all():
                raise SmagaError(f"texture {name} {getattr(self, name)!r}: expected 3 sRGB values in [0, 1]")
        if not self.frequency > 0:
            raise SmagaError(f"texture frequency {self.frequency}: must be > 0")
        if not 0.0 <= self.softness <= 0.5:
            raise SmagaError(f"texture softness {self.softness}: must be in [0, 0.5]")

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        """Sample the albedo.

        Args:
            uv: [P, 2] texture coordinates.

        Returns:
            [P, 3] sRGB albedo in [0, 1], float64.
        """
        uv = np.asarray(uv, np.float64)
        assert uv.ndim == 2 and uv.shape[1] == 2, f"uv {uv.shape} != [P, 2]"
        a, b = np.asarray(self.color_a, np.float64), np.asarray(self.color_b, np.float64)
        if self.kind == "solid":
            return np.broadcast_to(a, (uv.shape[0], 3)).copy()
        if self.kind == "stripes":
            t = np.radians(self.angle_deg)
            s = _soft_square(self.frequency * (uv[:, 0] * np.cos(t) + uv[:, 1] * np.sin(t)), self.softness)
        else:
            su = _soft_square(self.frequency * uv[:, 0], self.softness)
            sv = _soft_square(self.frequency * uv[:, 1], self.softness)
            s = su * sv + (1 - su) * (1 - sv)  # XNOR of the two square waves, smooth at the edges
        return s[:, None] * a + (1 - s[:, None]) * b


@dataclass(frozen=True)
class Layered:
    """A print at two scales: `base` with `overlay` mixed over it at `weight` (both procedural, same UV)."""

    base: Texture
    overlay: Texture
    weight: float = 0.35

    def __post_init__(self) -> None:
        if not 0.0 <= self.weight <= 1.0:
            raise SmagaError(f"layered texture weight {self.weight}: must be in [0, 1]")

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        """[P, 2] uv -> [P, 3] sRGB albedo in [0, 1]."""
        return (1.0 - self.weight) * self.base(uv) + self.weight * self.overlay(uv)
