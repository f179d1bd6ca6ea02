"""`smaga evaluate`: image, motion and 3D metrics of every method's renders (docs/evaluation.md).

The public API: the image metrics (`psnr`, `ssim`, `lpips_proxy`) and a method's render folder
(`MethodRenders`, what `smaga report` shows). The metrics files are the stage's output (docs/evaluation.md).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.evaluate.image_metrics import lpips_proxy, psnr, ssim
    from smaga.evaluate.renders import MethodRenders

__all__, __getattr__ = lazy_exports(__name__, {
    "image_metrics": ("lpips_proxy", "psnr", "ssim"),
    "renders": ("MethodRenders",),
})
