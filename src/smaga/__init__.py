"""smaga: Secondary Motion-Aware 3D clothed Gaussian Avatars, a reproducible pipeline.

Importing the package is cheap: no torch, no compiled extension. Each stage lives in its own subpackage
(`smaga.synth`, `smaga.render`, ...) and is run through `smaga <stage> [hydra overrides]`.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
