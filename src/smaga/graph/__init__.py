"""The velocity-encoded Gaussian graph: voxel-downsampled canonical Gaussians, kNN edges, A_ij, rest offsets."""
