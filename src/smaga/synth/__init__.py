"""The embedded benchmark: a skinned anny body driven by real mocap, a simulated garment, a mesh rasterizer."""
