// Hand-written backward of forward.cpp (the formulas of gsplat's rasterize_to_pixels_bwd, classic mode).
// Each tile walks its list back to front, sums the gradient of each (tile, Gaussian) pair over the tile's
// pixels and writes it to its own slot; a second pass sums each Gaussian's slots in tile order. No atomics,
// so the result does not depend on the thread count or on scheduling.
#include "common.h"

namespace smaga {

namespace {

constexpr int64_t kFixed = 6;  // per-pair slot: d means2d (2), d conic (3), d opacity (1), then d colour (D)

template <typename scalar_t>
void backward_tiles(const TileGrid& g, int64_t D, const scalar_t* means2d, const scalar_t* conics,
                    const scalar_t* colors, const scalar_t* opac, const scalar_t* bg, const int32_t* toff,
                    const int32_t* pair_gauss, const scalar_t* trans_final, const int32_t* n_contrib,
                    const scalar_t* v_image, const scalar_t* v_alpha_out, scalar_t alpha_max, scalar_t pix_off,
                    scalar_t* slots) {
  const int64_t ts = g.tile, P = ts * ts, tx = g.tiles_x(), T = g.per_image(), S = kFixed + D;
  for_each_tile(g.count(), [&](int64_t worker, int64_t workers) {
    std::vector<double> t_acc(P), acc_g(S);
    std::vector<scalar_t> t_fin_bg(P), behind(P * D), vimg(P * D), px(P), py(P);
    std::vector<int32_t> last(P);
    for (int64_t tile = worker; tile < g.count(); tile += workers) {
      const int64_t img = tile / T, t = tile % T;
      const int64_t x0 = (t % tx) * ts, y0 = (t / tx) * ts;
      int32_t max_last = 0;
      for (int64_t p = 0; p < P; ++p) {
        const int64_t x = x0 + p % ts, y = y0 + p / ts;
        px[p] = static_cast<scalar_t>(x) + pix_off;
        py[p] = static_cast<scalar_t>(y) + pix_off;
        if (x >= g.width || y >= g.height) {
          last[p] = 0;
          continue;
        }
        const int64_t pix = (img * g.height + y) * g.width + x;
        last[p] = n_contrib[pix];
        max_last = std::max(max_last, last[p]);
        t_acc[p] = static_cast<double>(trans_final[pix]);
        scalar_t bg_dot = 0;
        for (int64_t d = 0; d < D; ++d) {
          vimg[p * D + d] = v_image[pix * D + d];
          behind[p * D + d] = 0;
          bg_dot += bg[img * D + d] * v_image[pix * D + d];
        }
        // d out / d alpha_k through T_final: (v_alpha_out - bg . v_image) * T_final / (1 - alpha_k)
        t_fin_bg[p] = trans_final[pix] * (v_alpha_out[pix] - bg_dot);
      }
      const int32_t begin = toff[tile], end = toff[tile + 1];
      for (int32_t k = end - 1; k >= begin; --k) {
        scalar_t* slot = slots + static_cast<int64_t>(k) * S;
        std::fill(acc_g.begin(), acc_g.end(), 0.0);
        if (k - begin < max_last) {
          const int64_t gid = pair_gauss[k];
          const scalar_t mx = means2d[2 * gid], my = means2d[2 * gid + 1], o = opac[gid];
          const scalar_t* conic = conics + 3 * gid;
          const scalar_t cut = sigma_cut(o);
          const scalar_t* col = colors + D * gid;
          const Span sp = pair_span(mx, my, conic, cut, x0, y0, ts, pix_off);
          for (int64_t ly = sp.ly0; ly <= sp.ly1; ++ly)
          for (int64_t p = ly * ts + sp.lx0; p <= ly * ts + sp.lx1; ++p) {  // in the order of the full walk
            if (k - begin >= last[p]) continue;  // after this pixel's last composited Gaussian
            const scalar_t dx = mx - px[p], dy = my - py[p];
            scalar_t sigma, vis, alpha;
            if (!pair_alpha(dx, dy, conic, o, cut, alpha_max, sigma, vis, alpha)) continue;
            const scalar_t one_minus = scalar_t(1) - alpha;
            const scalar_t ra = scalar_t(1) / one_minus;
            t_acc[p] /= static_cast<double>(one_minus);  // T before this Gaussian, in double: no drift
            const scalar_t t_k = static_cast<scalar_t>(t_acc[p]);
            const scalar_t fac = alpha * t_k;
            scalar_t* b = &behind[p * D];
            const scalar_t* vi = &vimg[p * D];
            scalar_t v_alpha = 0;
            for (int64_t d = 0; d < D; ++d) {
              acc_g[kFixed + d] += static_cast<double>(fac * vi[d]);
              v_alpha += (col[d] * t_k - b[d] * ra) * vi[d];
            }
            v_alpha += t_fin_bg[p] * ra;
            if (o * vis <= alpha_max) {  // alpha was not clamped
              const scalar_t v_sigma = -o * vis * v_alpha;
              acc_g[0] += static_cast<double>(v_sigma * (conic[0] * dx + conic[1] * dy));
              acc_g[1] += static_cast<double>(v_sigma * (conic[1] * dx + conic[2] * dy));
              acc_g[2] += static_cast<double>(scalar_t(0.5) * v_sigma * dx * dx);
              acc_g[3] += static_cast<double>(v_sigma * dx * dy);
              acc_g[4] += static_cast<double>(scalar_t(0.5) * v_sigma * dy * dy);
              acc_g[5] += static_cast<double>(vis * v_alpha);
            }
            for (int64_t d = 0; d < D; ++d) b[d] += col[d] * fac;
          }
        }
        for (int64_t s = 0; s < S; ++s) slot[s] = static_cast<scalar_t>(acc_g[s]);
      }
    }
  });
}

}  // namespace

// Gradients of rasterize_forward w.r.t. means2d [I*N, 2], conics [I*N, 3], colors [I*N, D], opacities [I*N].
std::vector<at::Tensor> rasterize_backward(const at::Tensor& means2d, const at::Tensor& conics,
                                           const at::Tensor& colors, const at::Tensor& opacities,
                                           const at::Tensor& background, const at::Tensor& tile_offsets,
                                           const at::Tensor& pair_gauss, const at::Tensor& gauss_offsets,
                                           const at::Tensor& gauss_pairs, const at::Tensor& trans_final,
                                           const at::Tensor& n_contrib, const at::Tensor& v_image,
                                           const at::Tensor& v_alpha, int64_t height, int64_t width,
                                           int64_t tile, double alpha_max, double pixel_offset) {
  const int64_t G = means2d.size(0), D = colors.size(1), I = background.size(0), M = pair_gauss.numel();
  const TileGrid g{I, height, width, tile};
  TORCH_CHECK(v_image.sizes() == at::IntArrayRef({I, height, width, D}), "v_image shape ", v_image.sizes());
  TORCH_CHECK(v_alpha.sizes() == at::IntArrayRef({I, height, width}), "v_alpha shape ", v_alpha.sizes());
  TORCH_CHECK(gauss_offsets.numel() == G + 1 && gauss_pairs.numel() == M, "inconsistent binning");
  for (const auto* t : {&means2d, &conics, &colors, &opacities, &background, &trans_final, &n_contrib, &v_image,
                        &v_alpha, &gauss_offsets, &gauss_pairs})
    TORCH_CHECK(t->is_contiguous() && t->device().is_cpu(), "rasterize_backward: inputs must be contiguous CPU");
  const int64_t S = kFixed + D;
  auto opt = means2d.options();
  at::Tensor slots = at::empty({M, S}, opt);
  at::Tensor v_means2d = at::empty({G, 2}, opt), v_conics = at::empty({G, 3}, opt);
  at::Tensor v_colors = at::empty({G, D}, opt), v_opac = at::empty({G}, opt);
  AT_DISPATCH_FLOATING_TYPES(means2d.scalar_type(), "rasterize_backward", [&] {
    backward_tiles<scalar_t>(g, D, means2d.data_ptr<scalar_t>(), conics.data_ptr<scalar_t>(),
                             colors.data_ptr<scalar_t>(), opacities.data_ptr<scalar_t>(),
                             background.data_ptr<scalar_t>(), tile_offsets.data_ptr<int32_t>(),
                             pair_gauss.data_ptr<int32_t>(), trans_final.data_ptr<scalar_t>(),
                             n_contrib.data_ptr<int32_t>(), v_image.data_ptr<scalar_t>(),
                             v_alpha.data_ptr<scalar_t>(), static_cast<scalar_t>(alpha_max),
                             static_cast<scalar_t>(pixel_offset), slots.data_ptr<scalar_t>());
    const scalar_t* sl = slots.data_ptr<scalar_t>();
    const int32_t* goff = gauss_offsets.data_ptr<int32_t>();
    const int32_t* gp = gauss_pairs.data_ptr<int32_t>();
    scalar_t *vm = v_means2d.data_ptr<scalar_t>(), *vc = v_conics.data_ptr<scalar_t>();
    scalar_t *vcol = v_colors.data_ptr<scalar_t>(), *vo = v_opac.data_ptr<scalar_t>();
    at::parallel_for(0, G, 256, [&](int64_t b, int64_t e) {
      std::vector<double> sum(S);
      for (int64_t i = b; i < e; ++i) {
        std::fill(sum.begin(), sum.end(), 0.0);
        for (int32_t j = goff[i]; j < goff[i + 1]; ++j) {  // this Gaussian's pairs, in tile order
          const scalar_t* s = sl + static_cast<int64_t>(gp[j]) * S;
          for (int64_t c = 0; c < S; ++c) sum[c] += static_cast<double>(s[c]);
        }
        vm[2 * i] = static_cast<scalar_t>(sum[0]);
        vm[2 * i + 1] = static_cast<scalar_t>(sum[1]);
        for (int c = 0; c < 3; ++c) vc[3 * i + c] = static_cast<scalar_t>(sum[2 + c]);
        vo[i] = static_cast<scalar_t>(sum[5]);
        for (int64_t d = 0; d < D; ++d) vcol[D * i + d] = static_cast<scalar_t>(sum[kFixed + d]);
      }
    });
  });
  return {v_means2d, v_conics, v_colors, v_opac};
}

}  // namespace smaga
