"""`smaga evaluate`: image, motion and 3D metrics of every method's renders (docs/evaluation.md).

The public API: the image metrics (`psnr`, `ssim`, `lpips_proxy`), a method's render folder (`MethodRenders`,
what `smaga report` shows) and the scoring of one method's renders against a prepared subject (`score_method`,
`summarise`, `load_lpips`: what `smaga animate` scores a new motion's truth with). The metrics files are the
stage's output (docs/evaluation.md).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.evaluate.image_metrics import lpips_proxy, psnr, ssim
    from smaga.evaluate.real_lpips import load as load_lpips
    from smaga.evaluate.renders import MethodRenders
    from smaga.evaluate.scoring import score_method, summarise

__all__, __getattr__ = lazy_exports(__name__, {
    "image_metrics": ("lpips_proxy", "psnr", "ssim"),
    "real_lpips": ("load_lpips=load",),
    "renders": ("MethodRenders",),
    "scoring": ("score_method", "summarise"),
})
