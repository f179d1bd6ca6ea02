// Forward alpha compositing over 2D Gaussians, one tile per task. Mirrors _torch_impl.rasterize_tiles.
#include "common.h"

namespace smaga {

namespace {

template <typename scalar_t>
void forward_tiles(const TileGrid& g, int64_t D, const scalar_t* means2d, const scalar_t* conics,
                   const scalar_t* colors, const scalar_t* opac, const scalar_t* bg, const int32_t* toff,
                   const int32_t* pair_gauss, scalar_t alpha_max, scalar_t pix_off, scalar_t* image,
                   scalar_t* trans_final, int32_t* n_contrib) {
  const int64_t ts = g.tile, P = ts * ts, tx = g.tiles_x(), T = g.per_image();
  const scalar_t tmin = trans_min<scalar_t>();
  for_each_tile(g.count(), [&](int64_t worker, int64_t workers) {
    // per-worker scratch, reused by every tile of this worker (no per-pixel allocation)
    std::vector<double> t_acc(P);  // running transmittance, accumulated in double like torch.cumprod
    std::vector<scalar_t> t_cur(P), acc(P * D), px(P), py(P);
    std::vector<int32_t> last(P);
    std::vector<uint8_t> done(P);
    for (int64_t tile = worker; tile < g.count(); tile += workers) {
      const int64_t img = tile / T, t = tile % T;
      const int64_t x0 = (t % tx) * ts, y0 = (t / tx) * ts;
      int64_t active = 0;
      for (int64_t p = 0; p < P; ++p) {
        const int64_t x = x0 + p % ts, y = y0 + p / ts;
        const bool inside = x < g.width && y < g.height;
        done[p] = !inside;
        active += inside;
        px[p] = static_cast<scalar_t>(x) + pix_off;
        py[p] = static_cast<scalar_t>(y) + pix_off;
        t_acc[p] = 1.0;
        t_cur[p] = scalar_t(1);
        last[p] = 0;
      }
      std::fill(acc.begin(), acc.end(), scalar_t(0));
      const int32_t begin = toff[tile], end = toff[tile + 1];
      for (int32_t k = begin; k < end && active > 0; ++k) {
        const int64_t gid = pair_gauss[k];
        const scalar_t mx = means2d[2 * gid], my = means2d[2 * gid + 1], o = opac[gid];
        const scalar_t* conic = conics + 3 * gid;
        const scalar_t cut = sigma_cut(o);
        const scalar_t* col = colors + D * gid;
        const Span sp = pair_span(mx, my, conic, cut, x0, y0, ts, pix_off);
        for (int64_t ly = sp.ly0; ly <= sp.ly1; ++ly)
        for (int64_t p = ly * ts + sp.lx0; p <= ly * ts + sp.lx1; ++p) {
          if (done[p]) continue;
          scalar_t sigma, vis, alpha;
          if (!pair_alpha(mx - px[p], my - py[p], conic, o, cut, alpha_max, sigma, vis, alpha)) continue;
          const double next_acc = t_acc[p] * static_cast<double>(scalar_t(1) - alpha);
          const scalar_t next_t = static_cast<scalar_t>(next_acc);
          if (next_t <= tmin) {  // this Gaussian is not composited; the pixel is finished
            done[p] = 1;
            --active;
            continue;
          }
          const scalar_t w = alpha * t_cur[p];
          scalar_t* a = &acc[p * D];
          for (int64_t d = 0; d < D; ++d) a[d] += w * col[d];
          t_acc[p] = next_acc;
          t_cur[p] = next_t;
          last[p] = k - begin + 1;
        }
      }
      for (int64_t p = 0; p < P; ++p) {
        const int64_t x = x0 + p % ts, y = y0 + p / ts;
        if (x >= g.width || y >= g.height) continue;
        const int64_t pix = (img * g.height + y) * g.width + x;
        for (int64_t d = 0; d < D; ++d) image[pix * D + d] = acc[p * D + d] + t_cur[p] * bg[img * D + d];
        trans_final[pix] = t_cur[p];
        n_contrib[pix] = last[p];
      }
    }
  });
}

}  // namespace

// means2d [I*N, 2], conics [I*N, 3], colors [I*N, D], opacities [I*N], background [I, D], binning from
// bin_tiles -> image [I, H, W, D], trans_final [I, H, W] (T after the last composited Gaussian),
// n_contrib [I, H, W] int32 (how far into its tile's list each pixel composited).
std::vector<at::Tensor> rasterize_forward(const at::Tensor& means2d, const at::Tensor& conics,
                                          const at::Tensor& colors, const at::Tensor& opacities,
                                          const at::Tensor& background, const at::Tensor& tile_offsets,
                                          const at::Tensor& pair_gauss, int64_t height, int64_t width,
                                          int64_t tile, double alpha_max, double pixel_offset) {
  const int64_t G = means2d.size(0), D = colors.size(1), I = background.size(0);
  TORCH_CHECK(means2d.sizes() == at::IntArrayRef({G, 2}) && conics.sizes() == at::IntArrayRef({G, 3}) &&
                  colors.size(0) == G && opacities.sizes() == at::IntArrayRef({G}) &&
                  background.sizes() == at::IntArrayRef({I, D}),
              "rasterize_forward: inconsistent shapes");
  const TileGrid g{I, height, width, tile};
  TORCH_CHECK(tile_offsets.numel() == g.count() + 1, "tile_offsets has ", tile_offsets.numel(), " entries");
  for (const auto* t : {&means2d, &conics, &colors, &opacities, &background, &tile_offsets, &pair_gauss})
    TORCH_CHECK(t->is_contiguous() && t->device().is_cpu(), "rasterize_forward: inputs must be contiguous CPU");
  auto opt = means2d.options();
  at::Tensor image = at::empty({I, height, width, D}, opt);
  at::Tensor trans = at::empty({I, height, width}, opt);
  at::Tensor n_contrib = at::empty({I, height, width}, opt.dtype(at::kInt));
  AT_DISPATCH_FLOATING_TYPES(means2d.scalar_type(), "rasterize_forward", [&] {
    forward_tiles<scalar_t>(g, D, means2d.data_ptr<scalar_t>(), conics.data_ptr<scalar_t>(),
                            colors.data_ptr<scalar_t>(), opacities.data_ptr<scalar_t>(),
                            background.data_ptr<scalar_t>(), tile_offsets.data_ptr<int32_t>(),
                            pair_gauss.data_ptr<int32_t>(), static_cast<scalar_t>(alpha_max),
                            static_cast<scalar_t>(pixel_offset), image.data_ptr<scalar_t>(),
                            trans.data_ptr<scalar_t>(), n_contrib.data_ptr<int32_t>());
  });
  return {image, trans, n_contrib};
}

}  // namespace smaga
