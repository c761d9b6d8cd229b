// The tiled schedule of tower inference, shared by tower_infer and the packed towers: the batch in
// tiles of kTowerTile samples; each thread pushes its tile through every layer between two ping-pong
// buffers of max_width x kTowerTile (thread_local, so they stay in L2 from call to call), the last
// layer straight into Y. No full-batch activation is ever stored.
#pragma once

#include <algorithm>
#include <cstddef>

#include "common/aligned.h"
#include "kernels/tower.h"

namespace ir2l::kernels {

// layer(l, n, in, ldin, out, ldout) runs layer l over the n samples of one tile. threads: the size of
// the team over the tiles (one tile, or threads <= 1: no team, the calling thread).
template <class LayerFn>
void infer_in_tiles(int N, int num_layers, int max_width, int threads, const float* X, int ldx, float* Y, int ldy,
                    const LayerFn& layer) {
  const int tiles = (N + kTowerTile - 1) / kTowerTile;
#pragma omp parallel if (tiles > 1 && threads > 1) num_threads(threads)
  {
    thread_local AlignedVector<float> buf[2];
    const std::size_t need = static_cast<std::size_t>(max_width) * kTowerTile;
    for (auto& b : buf)
      if (b.size() < need) b.resize(need);
#pragma omp for schedule(dynamic, 1)
    for (int t = 0; t < tiles; ++t) {
      const int n0 = t * kTowerTile;
      const int n = std::min(kTowerTile, N - n0);
      const float* in = X + n0;
      int ldin = ldx;
      for (int l = 0; l < num_layers; ++l) {
        const bool last = l + 1 == num_layers;
        float* out = last ? Y + n0 : buf[l % 2].data();
        const int ldout = last ? ldy : kTowerTile;
        layer(l, n, in, ldin, out, ldout);
        in = out;
        ldin = ldout;
      }
    }
  }
}

}  // namespace ir2l::kernels
