// Python bindings of the CPU rasterizer (loaded lazily by smaga.render._backend).
#include <torch/extension.h>

#include "common.h"

PYBIND11_MODULE(TORCH_EXTENSION_NAME, m) {
  m.doc() = "smaga CPU rasterizers: Gaussians (tile binning, forward, hand-written backward), the mesh z-buffer";
  m.def("bin_tiles", &smaga::bin_tiles, "tile binning (front to back)");
  m.def("rasterize_forward", &smaga::rasterize_forward, "alpha compositing, forward");
  m.def("rasterize_backward", &smaga::rasterize_backward, "alpha compositing, backward");
  m.def("zbuffer", &smaga::zbuffer, "mesh z-buffer candidate loop (smaga.scene.raster)");
}
