"""Splat the decoded node Gaussians with `smaga.render` (black background, like the prepared frames)."""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from smaga.smad.simulator import NodeGaussians


def render_frames(frames: list[NodeGaussians], viewmats: Tensor, Ks: Tensor, width: int, height: int,
                  config: Any) -> Tensor:
    """Images [F, C, H, W, 3] of F frames seen by C cameras (viewmats [C, 4, 4], Ks [F, C, 3, 3]: each frame's
    intrinsics, `camera_tensors`)."""
    from smaga.render import render

    assert viewmats.ndim == 3 and viewmats.shape[1:] == (4, 4), f"viewmats {tuple(viewmats.shape)} != [C, 4, 4]"
    C = viewmats.shape[0]
    assert Ks.shape == (len(frames), C, 3, 3), f"Ks {tuple(Ks.shape)} != [{len(frames)}, {C}, 3, 3]"
    out = []
    for g, K in zip(frames, Ks):
        r = render(g.means, g.quats, g.scales, g.opacities, g.colours, viewmats, K, width, height, config=config)
        out.append(r.image)
    return torch.stack(out)
