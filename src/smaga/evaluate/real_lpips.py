"""Real LPIPS (Zhang et al. 2018), used only when the `lpips` package and its backbone weights are local.

The `lpips` package ships its linear heads but fetches the torchvision backbone from the internet on first
use; this machine has no internet, so the metric runs only when that checkpoint is already in torch's hub
cache. Anything else is reported as `lpips_proxy`, never as `lpips`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

# torchvision checkpoints the lpips backbones load (file names fixed by torchvision's model URLs)
BACKBONE_FILES = {
    "alex": "alexnet-owt-7be5be79.pth",
    "vgg": "vgg16-397923af.pth",
    "squeeze": "squeezenet1_1-b8a52dc0.pth",
}

Metric = Callable[[np.ndarray, np.ndarray, "np.ndarray | None"], float]


def backbone_path(net: str) -> Path | None:
    """The local backbone checkpoint of `net`, or None when `lpips` is not installed or it is not cached."""
    try:
        import lpips  # noqa: F401
        import torch
    except ImportError:
        return None
    if net not in BACKBONE_FILES:
        return None
    path = Path(torch.hub.get_dir()) / "checkpoints" / BACKBONE_FILES[net]
    return path if path.is_file() else None


def load(net: str) -> Metric | None:
    """A function (pred [H,W,3], gt [H,W,3], mask [H,W] | None) -> LPIPS, or None when unavailable."""
    if backbone_path(net) is None:
        return None
    import lpips
    import torch

    model = lpips.LPIPS(net=net, spatial=True, verbose=False).eval()

    def metric(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> float:
        assert pred.shape == gt.shape and pred.ndim == 3 and pred.shape[-1] == 3, f"{pred.shape} vs {gt.shape}"
        # LPIPS expects [-1, 1] inputs (normalize=False); feeding [0, 1] is the common bug
        x, y = (torch.from_numpy(np.ascontiguousarray(a.transpose(2, 0, 1)))[None].float() * 2 - 1 for a in (pred, gt))
        with torch.no_grad():
            dist = model(x, y)[0, 0].numpy()
        if mask is None:
            return float(dist.mean())
        return float(dist[mask].mean()) if mask.any() else 0.0

    return metric
