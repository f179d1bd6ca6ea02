"""The embedded benchmark: a skinned anny body driven by real mocap and a simulated garment, rendered by the
ground-truth mesh rasterizer of `smaga.scene`."""
