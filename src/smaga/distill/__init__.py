"""The `distill` stage (PGI): time-averaged 4D NeRF density -> threshold -> clustered canonical Gaussians."""
