"""The `nerf4d` stage: a deformable 4D NeRF (skeleton-guided canonicalisation + learned residual, K-Planes field)."""
