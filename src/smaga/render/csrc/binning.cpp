// Tile binning: which Gaussians touch which tile, front to back. Mirrors smaga.render._torch_impl.bin_tiles.
#include "common.h"

namespace smaga {

namespace {

template <typename scalar_t>
void tile_rect(const scalar_t* m, const int32_t* r, int64_t ts, int64_t tx, int64_t ty, int32_t rect[4]) {
  // Same arithmetic as gsplat's _isect_tiles: floor / ceil of (mean +- radius) / tile, clamped to the grid.
  const scalar_t t = static_cast<scalar_t>(ts);
  const scalar_t mx = m[0] / t, my = m[1] / t;
  const scalar_t rx = static_cast<scalar_t>(r[0]) / t, ry = static_cast<scalar_t>(r[1]) / t;
  auto clamp = [](int64_t v, int64_t hi) { return static_cast<int32_t>(std::min<int64_t>(std::max<int64_t>(v, 0), hi)); };
  rect[0] = clamp(static_cast<int64_t>(std::floor(mx - rx)), tx);
  rect[1] = clamp(static_cast<int64_t>(std::floor(my - ry)), ty);
  rect[2] = clamp(static_cast<int64_t>(std::ceil(mx + rx)), tx);
  rect[3] = clamp(static_cast<int64_t>(std::ceil(my + ry)), ty);
  if (r[0] <= 0 || r[1] <= 0) rect[2] = rect[0];  // culled: empty rectangle
}

}  // namespace

// means2d [I, N, 2], radii [I, N, 2] int32, depths [I, N] ->
//   tile_offsets [I*T + 1] int32: pairs of tile t are pair_gauss[tile_offsets[t] : tile_offsets[t+1]]
//   pair_gauss [M] int32: flat Gaussian id (i*N + g) of each pair, sorted by (image, tile, depth, id)
//   gauss_offsets [I*N + 1] int32, gauss_pairs [M] int32: the pairs of each Gaussian (CSR, tile order),
//   which lets the backward reduce per-pair gradients without atomics in a fixed order.
std::vector<at::Tensor> bin_tiles(const at::Tensor& means2d, const at::Tensor& radii, const at::Tensor& depths,
                                  int64_t height, int64_t width, int64_t tile) {
  TORCH_CHECK(means2d.dim() == 3 && means2d.size(2) == 2, "means2d must be [I, N, 2], got ", means2d.sizes());
  const int64_t I = means2d.size(0), N = means2d.size(1);
  TORCH_CHECK(radii.sizes() == means2d.sizes() && radii.scalar_type() == at::kInt, "radii must be int32 [I, N, 2]");
  TORCH_CHECK(depths.dim() == 2 && depths.size(0) == I && depths.size(1) == N, "depths must be [I, N]");
  TORCH_CHECK(means2d.is_contiguous() && radii.is_contiguous() && depths.is_contiguous(), "inputs must be contiguous");
  const TileGrid grid{I, height, width, tile};
  const int64_t tx = grid.tiles_x(), ty = grid.tiles_y(), T = grid.per_image();
  auto i32 = at::TensorOptions().dtype(at::kInt);
  std::vector<int32_t> rects(I * N * 4);
  at::Tensor gauss_offsets = at::zeros({I * N + 1}, i32);
  at::Tensor tile_offsets = at::zeros({I * T + 1}, i32);
  int32_t* goff = gauss_offsets.data_ptr<int32_t>();
  int32_t* toff = tile_offsets.data_ptr<int32_t>();
  const int32_t* rad = radii.data_ptr<int32_t>();

  AT_DISPATCH_FLOATING_TYPES(means2d.scalar_type(), "bin_tiles", [&] {
    const scalar_t* m = means2d.data_ptr<scalar_t>();
    for (int64_t i = 0; i < I * N; ++i) tile_rect<scalar_t>(m + 2 * i, rad + 2 * i, tile, tx, ty, &rects[4 * i]);
  });
  int64_t total = 0;
  for (int64_t i = 0; i < I * N; ++i) {
    const int32_t* r = &rects[4 * i];
    const int64_t n = std::max(0, r[2] - r[0]) * std::max(0, r[3] - r[1]);
    goff[i] = static_cast<int32_t>(total);
    total += n;
    const int64_t img = i / N;
    for (int32_t y = r[1]; y < r[3]; ++y)
      for (int32_t x = r[0]; x < r[2]; ++x) toff[img * T + y * tx + x + 1] += 1;
  }
  TORCH_CHECK(total < (int64_t(1) << 31), "too many tile-Gaussian pairs for int32: ", total);
  goff[I * N] = static_cast<int32_t>(total);
  for (int64_t t = 0; t < I * T; ++t) toff[t + 1] += toff[t];

  at::Tensor pair_gauss = at::empty({total}, i32);
  at::Tensor gauss_pairs = at::empty({total}, i32);
  int32_t* pg = pair_gauss.data_ptr<int32_t>();
  int32_t* gp = gauss_pairs.data_ptr<int32_t>();
  std::vector<int32_t> cursor(toff, toff + I * T);
  std::vector<int32_t> order;
  order.reserve(N);
  AT_DISPATCH_FLOATING_TYPES(depths.scalar_type(), "bin_tiles_fill", [&] {
    const scalar_t* d = depths.data_ptr<scalar_t>();
    for (int64_t img = 0; img < I; ++img) {
      order.clear();
      for (int32_t g = 0; g < N; ++g)
        if (goff[img * N + g + 1] > goff[img * N + g]) order.push_back(g);
      // front to back; ties by index, exactly like torch.sort(stable=True)
      std::stable_sort(order.begin(), order.end(),
                       [&](int32_t a, int32_t b) { return d[img * N + a] < d[img * N + b]; });
      for (int32_t g : order) {
        const int64_t flat = img * N + g;
        const int32_t* r = &rects[4 * flat];
        int32_t j = goff[flat];
        for (int32_t y = r[1]; y < r[3]; ++y)
          for (int32_t x = r[0]; x < r[2]; ++x) {
            const int32_t slot = cursor[img * T + y * tx + x]++;
            pg[slot] = static_cast<int32_t>(flat);
            gp[j++] = slot;
          }
      }
    }
  });
  return {tile_offsets, pair_gauss, gauss_offsets, gauss_pairs};
}

}  // namespace smaga
