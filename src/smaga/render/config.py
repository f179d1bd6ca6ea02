"""Schema of the `render` config group: how Gaussians are splatted (conf/render/default.yaml)."""

from __future__ import annotations

from dataclasses import dataclass

BACKENDS = ("auto", "cpp", "torch", "gsplat")
MODES = ("classic", "inria")


@dataclass
class RenderConfig:
    """Options of `smaga.render.render`; docs/render.md explains each choice."""

    # auto: gsplat on a CUDA device when gsplat is installed, else the C++ CPU rasterizer, falling back to
    # pure torch with a warning when the C++ build fails. cpp | torch | gsplat force one (an error if it
    # cannot run). torch is the slow, plainly written oracle of the tests.
    backend: str = "auto"
    # tile edge in pixels used for binning and compositing; 8 is fastest on CPU (16 was 1.4-2.4x slower),
    # gsplat's kernels want 16. Which tiles a Gaussian touches changes the image very slightly.
    tile_size: int = 8
    # classic: gsplat's rasterize_mode="classic" (alpha <= 0.999, pixel centres at +0.5, radius 3.33 sigma
    # per axis). inria: the original 3DGS code (alpha <= 0.99, pixel centres at integers, radius 3 sigma of
    # the major axis, square). gsplat supports classic only.
    mode: str = "classic"
    # added to both diagonal entries of every 2D covariance (anti-aliasing low-pass filter, in pixels^2)
    eps2d: float = 0.3
    # Gaussians whose camera-space depth is not inside (near_plane, far_plane) are culled (metres)
    near_plane: float = 0.01
    far_plane: float = 1e10

    def check(self) -> None:
        """Raise SmagaError naming the field when a value is outside its domain."""
        from smaga.errors import SmagaError

        if self.backend not in BACKENDS:
            raise SmagaError(f"render.backend: '{self.backend}' is not one of {', '.join(BACKENDS)}")
        if self.mode not in MODES:
            raise SmagaError(f"render.mode: '{self.mode}' is not one of {', '.join(MODES)}")
        if not 1 <= self.tile_size <= 64:
            raise SmagaError(f"render.tile_size: {self.tile_size} is outside 1..64")
        if self.eps2d < 0:
            raise SmagaError(f"render.eps2d: {self.eps2d} is negative")
        if not 0 < self.near_plane < self.far_plane:
            raise SmagaError(f"render.near_plane/far_plane: need 0 < near < far, got {self.near_plane}, "
                             f"{self.far_plane}")
