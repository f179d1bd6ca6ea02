// The candidate loop of the synthetic benchmark's mesh z-buffer (smaga.scene.raster._resolve). The per-triangle
// set-up (edge coefficients over the signed area, 1/z, boxes) stays in numpy; this walks every pixel centre of
// each triangle's box in face order with the numpy loop's float64 expressions in the same order (no FMA:
// -ffp-contract=off), so face ids, depths and barycentrics equal the numpy reference bit for bit. A strict
// depth test in ascending face order keeps the lowest face id on ties, as the reference's scatter-min does.
#include "common.h"

namespace smaga {

// coef [T, 6] float64 (A0 B0 C0 A1 B1 C1, relative to the box origin's pixel centre), inv_z [T, 3] float64,
// box [T, 4] int64 (xmin, ymin, width, height of the box), face [T] int64 ascending ->
//   face_id [H*W] int64 (-1 background), depth [H*W] float64 (inf background), bary [H*W, 3] float64.
std::vector<at::Tensor> zbuffer(const at::Tensor& coef, const at::Tensor& inv_z, const at::Tensor& box,
                                const at::Tensor& face, int64_t width, int64_t height) {
  const int64_t T = face.numel();
  TORCH_CHECK(coef.sizes() == at::IntArrayRef({T, 6}) && inv_z.sizes() == at::IntArrayRef({T, 3}) &&
                  box.sizes() == at::IntArrayRef({T, 4}),
              "zbuffer: inconsistent shapes");
  TORCH_CHECK(coef.scalar_type() == at::kDouble && inv_z.scalar_type() == at::kDouble &&
                  box.scalar_type() == at::kLong && face.scalar_type() == at::kLong,
              "zbuffer: coef and inv_z must be float64, box and face int64");
  for (const auto* t : {&coef, &inv_z, &box, &face})
    TORCH_CHECK(t->is_contiguous() && t->device().is_cpu(), "zbuffer: inputs must be contiguous CPU");
  const int64_t n_pix = width * height;
  auto f64 = at::TensorOptions().dtype(at::kDouble);
  at::Tensor best_z = at::full({n_pix}, std::numeric_limits<double>::infinity(), f64);
  at::Tensor best_f = at::full({n_pix}, -1, at::TensorOptions().dtype(at::kLong));
  at::Tensor best_b = at::zeros({n_pix, 3}, f64);
  double *bz = best_z.data_ptr<double>(), *bb = best_b.data_ptr<double>();
  int64_t* bf = best_f.data_ptr<int64_t>();
  const double *cf = coef.data_ptr<double>(), *iz = inv_z.data_ptr<double>();
  const int64_t *bx = box.data_ptr<int64_t>(), *fc = face.data_ptr<int64_t>();
  for (int64_t t = 0; t < T; ++t) {
    const double* c = cf + 6 * t;
    const double* z = iz + 3 * t;
    const int64_t x0 = bx[4 * t], y0 = bx[4 * t + 1], bw = bx[4 * t + 2], bh = bx[4 * t + 3];
    TORCH_CHECK(x0 >= 0 && y0 >= 0 && x0 + bw <= width && y0 + bh <= height, "zbuffer: box ", t, " off the image");
    for (int64_t ly = 0; ly < bh; ++ly) {
      for (int64_t lx = 0; lx < bw; ++lx) {
        const double fx = static_cast<double>(lx), fy = static_cast<double>(ly);
        const double b0 = c[0] * fx + c[1] * fy + c[2];
        const double b1 = c[3] * fx + c[4] * fy + c[5];
        const double b2 = 1.0 - b0 - b1;
        if (!(b0 >= 0 && b1 >= 0 && b2 >= 0)) continue;
        const double w0 = b0 * z[0], w1 = b1 * z[1], w2 = b2 * z[2];
        const double depth = 1.0 / (w0 + w1 + w2);
        const int64_t pix = (y0 + ly) * width + x0 + lx;
        if (depth < bz[pix]) {
          bz[pix] = depth;
          bf[pix] = fc[t];
          bb[3 * pix] = w0 * depth;
          bb[3 * pix + 1] = w1 * depth;
          bb[3 * pix + 2] = w2 * depth;
        }
      }
    }
  }
  return {best_f, best_z, best_b};
}

}  // namespace smaga
