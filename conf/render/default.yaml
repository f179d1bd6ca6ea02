# Gaussian splatting (schema and field docs: smaga.render.config.RenderConfig; docs/render.md).
backend: auto
tile_size: 8
mode: classic
eps2d: 0.3
near_plane: 0.01
far_plane: 1.0e10
