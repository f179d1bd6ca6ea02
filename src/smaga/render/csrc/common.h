// Shared pieces of the CPU rasterizer: the per-pair alpha rule, tile geometry, entry-point declarations.
// Conventions are gsplat 1.5.3 "classic" (see docs/render.md); the pure-torch twin is
// smaga/render/_torch_impl.py and must evaluate every expression below in the same order.
#pragma once

// ATen alone, not torch/extension.h: the kernels need no pybind11 or C++ frontend, and each file compiles in a
// fraction of the time (ext.cpp, the bindings, includes the rest)
#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace smaga {

// Pixels whose Gaussian weight is below this are skipped (gsplat ALPHA_THRESHOLD).
template <typename scalar_t>
inline scalar_t alpha_min() { return scalar_t(1) / scalar_t(255); }
// A Gaussian that would push transmittance to or below this ends the pixel (and is not composited).
template <typename scalar_t>
inline scalar_t trans_min() { return scalar_t(1e-4); }

// Pairs with sigma above this cannot reach alpha_min: alpha = o exp(-sigma) < (1/255) exp(-1e-3), far outside
// any rounding error, so they are skipped before the exp without changing a single decision.
template <typename scalar_t>
inline scalar_t sigma_cut(scalar_t opacity) {
  return static_cast<scalar_t>(std::log(255.0 * static_cast<double>(opacity)) + 1e-3);
}

// alpha of one (pixel, Gaussian) pair; returns false when the pair is skipped.
// exp is taken in double and rounded: it makes the result independent of the libm / SLEEF variant, so the
// C++ backend and the torch oracle take the same skip / stop decisions bit for bit.
template <typename scalar_t>
inline bool pair_alpha(scalar_t dx, scalar_t dy, const scalar_t* conic, scalar_t opacity, scalar_t cut,
                       scalar_t alpha_max, scalar_t& sigma, scalar_t& vis, scalar_t& alpha) {
  sigma = scalar_t(0.5) * (conic[0] * dx * dx + conic[2] * dy * dy) + conic[1] * dx * dy;
  if (sigma > cut || sigma < scalar_t(0)) return false;
  vis = static_cast<scalar_t>(std::exp(-static_cast<double>(sigma)));
  alpha = std::min(alpha_max, opacity * vis);
  return !(alpha < alpha_min<scalar_t>());
}

// The pixels of one tile a (tile, Gaussian) pair can reach: the bounding box of the ellipse sigma <= cut,
// as inclusive local ranges [lx0, lx1] x [ly0, ly1] of the tile (empty when lx0 > lx1). Every pixel outside it
// has sigma > cut, which pair_alpha skips, so walking the box alone changes no decision and no sum; the box is
// widened by one pixel so that the rounding of sigma near the boundary cannot hide a pixel pair_alpha keeps.
// On a skirt_long frame at SMAD's initial opacity about one pixel in six of a tile lies in its pair's ellipse.
struct Span {
  int64_t lx0, lx1, ly0, ly1;
};

template <typename scalar_t>
inline Span pair_span(scalar_t mx, scalar_t my, const scalar_t* conic, scalar_t cut, int64_t x0, int64_t y0,
                      int64_t ts, scalar_t pix_off) {
  const double a = conic[0], b = conic[1], c = conic[2], det = a * c - b * b, two_cut = 2.0 * static_cast<double>(cut);
  if (!(det > 0.0) || !(two_cut > 0.0) || !std::isfinite(det)) return {0, ts - 1, 0, ts - 1};
  const double ex = std::sqrt(two_cut * c / det) + 1.0, ey = std::sqrt(two_cut * a / det) + 1.0;
  // pixel x has its centre at x + pix_off, and reaches the Gaussian when |mx - x - pix_off| <= ex
  const double cx = static_cast<double>(mx) - static_cast<double>(pix_off) - static_cast<double>(x0);
  const double cy = static_cast<double>(my) - static_cast<double>(pix_off) - static_cast<double>(y0);
  auto lo = [ts](double v) { return static_cast<int64_t>(std::max(0.0, std::min(static_cast<double>(ts), std::ceil(v)))); };
  auto hi = [ts](double v) { return static_cast<int64_t>(std::max(-1.0, std::min(static_cast<double>(ts - 1), std::floor(v)))); };
  return {lo(cx - ex), hi(cx + ex), lo(cy - ey), hi(cy + ey)};
}

// Image and tile layout shared by binning, forward and backward.
struct TileGrid {
  int64_t images, height, width, tile;  // I, H, W, tile size in pixels
  int64_t tiles_x() const { return (width + tile - 1) / tile; }
  int64_t tiles_y() const { return (height + tile - 1) / tile; }
  int64_t per_image() const { return tiles_x() * tiles_y(); }
  int64_t count() const { return images * per_image(); }
};

// Tiles are dealt to workers round-robin (worker w takes tiles w, w + n, ...): the body sits in the middle of
// the image, so contiguous chunks would leave one thread idle. Each tile's result depends on that tile only,
// so the output is the same for every thread count.
template <typename F>
inline void for_each_tile(int64_t n_tiles, F&& body) {
  const int64_t workers = std::max<int64_t>(1, std::min<int64_t>(at::get_num_threads(), n_tiles));
  at::parallel_for(0, workers, 1, [&](int64_t begin, int64_t end) {
    for (int64_t w = begin; w < end; ++w) body(w, workers);
  });
}

std::vector<at::Tensor> bin_tiles(const at::Tensor& means2d, const at::Tensor& radii, const at::Tensor& depths,
                                  int64_t height, int64_t width, int64_t tile);
std::vector<at::Tensor> rasterize_forward(const at::Tensor& means2d, const at::Tensor& conics,
                                          const at::Tensor& colors, const at::Tensor& opacities,
                                          const at::Tensor& background, const at::Tensor& tile_offsets,
                                          const at::Tensor& pair_gauss, int64_t height, int64_t width,
                                          int64_t tile, double alpha_max, double pixel_offset);
std::vector<at::Tensor> rasterize_backward(const at::Tensor& means2d, const at::Tensor& conics,
                                           const at::Tensor& colors, const at::Tensor& opacities,
                                           const at::Tensor& background, const at::Tensor& tile_offsets,
                                           const at::Tensor& pair_gauss, const at::Tensor& gauss_offsets,
                                           const at::Tensor& gauss_pairs, const at::Tensor& trans_final,
                                           const at::Tensor& n_contrib, const at::Tensor& v_image,
                                           const at::Tensor& v_alpha, int64_t height, int64_t width,
                                           int64_t tile, double alpha_max, double pixel_offset);

std::vector<at::Tensor> zbuffer(const at::Tensor& coef, const at::Tensor& inv_z, const at::Tensor& box,
                                const at::Tensor& face, int64_t width, int64_t height);

}  // namespace smaga
