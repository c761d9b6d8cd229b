#include "kernels/packed_tower.h"

#include <omp.h>

#include <algorithm>

#include "kernels/bf16_gemm_hw.h"
#include "kernels/check.h"
#include "kernels/gemm.h"
#include "kernels/tower.h"
#include "kernels/tower_tiles.h"

namespace ir2l::kernels {
namespace {

// below this many multiply-adds per call the row split is not worth a parallel region
constexpr double kParallelMacs = 1 << 18;

GemmArgs layer_args(const PackedTower::Layer& L, int N, const float* in, int ldin, float* out, int ldout) {
  GemmArgs g;
  g.M = L.out;
  g.K = L.in;
  g.N = N;
  g.packed_a = L.a.data();
  g.bias = L.bias.data();
  g.act = L.act;
  g.precision = L.precision;
  g.B = in;
  g.ldb = ldin;
  g.C = out;
  g.ldc = ldout;
  return g;
}

// rows [m0, m1) of layer L's product g (its W as op(A)), on the BF16 unit where L was packed for it
void layer_rows(const PackedTower::Layer& L, GemmArgs g, int m0, int m1) {
  if (L.hw) {
    g.packed_a = nullptr;
    bf16_hw_gemm_rows(g, L.a_hw.data(), m0, m1);
  } else {
    gemm_rows(g, m0, m1);
  }
}

void check_job(const char* fn, const PackedJob& j, int N) {
  require_ptr(j.tower, fn, "tower");
  require(j.tower->valid(), fn, "tower is not packed (pack() after every parameter change)");
  require_matrix(j.X, j.tower->input_dim(), N, j.ldx, fn, "X");
  require_matrix(j.Y, j.tower->output_dim(), N, j.ldy, fn, "Y");
}

// columns [c0, c1) (c0 a multiple of gemm_col_block()) of a hidden layer run sample-major:
// h[N][ld] = act(in·Wᵀ + b) with in = Xᵀ (X stored [in][N], read transposed) for the first layer,
// else the previous layer's h. Every element gets the arithmetic of the whole-layer product.
void sample_major_columns(const PackedTower::Layer& lay, bool first, const float* in, int ldin, int N, float* h, int ld,
                          int c0, int c1) {
  GemmArgs g;
  g.trans_a = first;
  g.M = N;
  g.N = c1 - c0;
  g.K = lay.in;
  g.A = in;
  g.lda = ldin;
  g.bias_cols = lay.bias.data() + c0;
  g.act = lay.act;
  g.precision = lay.precision;
  g.C = h + c0;
  g.ldc = ld;
  if (lay.hw) {
    bf16_hw_gemm_packed_b(g, lay.bt_hw.data() + bf16_hw_packed_b_panel(c0, lay.in));
    return;
  }
  g.packed_b = lay.bt.data() + static_cast<long>(c0) * lay.in;  // panel c0 / NR starts at c0 * K
  gemm(g, false);
}

// N > kTowerTile: tiles of kTowerTile samples through every layer (infer_in_tiles, as tower_infer)
void infer_tiled(const PackedTower& t, const float* X, int ldx, int N, float* Y, int ldy, int threads) {
  infer_in_tiles(N, t.num_layers(), t.max_width(), threads, X, ldx, Y, ldy,
                 [&](int l, int n, const float* in, int ldin, float* out, int ldout) {
                   const PackedTower::Layer& L = t.layer(l);
                   if (L.hw)
                     layer_rows(L, layer_args(L, n, in, ldin, out, ldout), 0, L.out);
                   else
                     gemm(layer_args(L, n, in, ldin, out, ldout), false);
                 });
}

// N <= kPackedRowSplitMax: layer by layer, every job's layer split over the threads in units (row
// blocks of a feature-major layer, column panels of a sample-major one), one barrier per layer. A
// job runs sample-major where its tower pads less so (PackedTower::sample_major): hidden layers
// into [N][ld] activations, the output layer feature-major from them (B read transposed).
void infer_rows(const PackedJob* jobs, int count, int N, int threads) {
  const int ldn = round_up(N, 16);
  const int mr = gemm_row_block(), nr = gemm_col_block();
  // the calling thread's ping-pong buffers, two per job, shared with the team
  thread_local std::vector<AlignedVector<float>> bufs_tl;
  std::vector<AlignedVector<float>>& bufs = bufs_tl;  // (a reference: the team must see this thread's)
  if (bufs.size() < static_cast<std::size_t>(2 * count)) bufs.resize(static_cast<std::size_t>(2 * count));
  // per job: sample-major or not, and the leading dimension of its activations (also shared)
  thread_local std::vector<char> sm_tl;
  thread_local std::vector<int> ld_tl;
  sm_tl.resize(static_cast<std::size_t>(count));
  ld_tl.resize(static_cast<std::size_t>(count));
  int layers = 0;
  double macs = 0;
  for (int j = 0; j < count; ++j) {
    const PackedTower& t = *jobs[j].tower;
    const bool sm = t.sample_major(N);
    const int ldj = sm ? round_up(t.max_width(), 16) : ldn;
    sm_tl[static_cast<std::size_t>(j)] = sm;
    ld_tl[static_cast<std::size_t>(j)] = ldj;
    // [N][ldj] sample-major, [max_width][ldn] feature-major
    const std::size_t need = static_cast<std::size_t>(sm ? N : t.max_width()) * static_cast<std::size_t>(ldj);
    for (int k = 0; k < 2; ++k)
      if (bufs[static_cast<std::size_t>(2 * j + k)].size() < need)
        bufs[static_cast<std::size_t>(2 * j + k)].resize(need);
    layers = std::max(layers, t.num_layers());
    for (int l = 0; l < t.num_layers(); ++l) macs += static_cast<double>(t.layer(l).in) * t.layer(l).out * N;
  }
  const char* sm = sm_tl.data();
  const int* ld = ld_tl.data();
  // job j's units of layer l
  auto units = [&](int j, int l) {
    const PackedTower& t = *jobs[j].tower;
    if (l >= t.num_layers()) return 0;
    const int out = t.layer(l).out;
    return sm[j] && l + 1 < t.num_layers() ? (out + nr - 1) / nr : (out + mr - 1) / mr;
  };
  const bool par = threads > 1 && macs >= kParallelMacs;
#pragma omp parallel if (par) num_threads(threads)
  {
    const int T = omp_get_num_threads(), tid = omp_get_thread_num();
    for (int l = 0; l < layers; ++l) {
      int total = 0;
      for (int j = 0; j < count; ++j) total += units(j, l);
      // this thread's contiguous share of the units of all jobs' layer l
      const int b0 = static_cast<int>(static_cast<long>(total) * tid / T);
      const int b1 = static_cast<int>(static_cast<long>(total) * (tid + 1) / T);
      int base = 0;
      for (int j = 0; j < count && base < b1; ++j) {
        const PackedTower& t = *jobs[j].tower;
        const int nb = units(j, l);
        const int lo = std::max(b0, base), hi = std::min(b1, base + nb);
        if (lo < hi) {
          const PackedTower::Layer& L = t.layer(l);
          const bool last = l + 1 == t.num_layers();
          const float* in = l == 0 ? jobs[j].X : bufs[static_cast<std::size_t>(2 * j + (l - 1) % 2)].data();
          const int ldin = l == 0 ? jobs[j].ldx : ld[j];
          float* out = last ? jobs[j].Y : bufs[static_cast<std::size_t>(2 * j + l % 2)].data();
          const int ldout = last ? jobs[j].ldy : ld[j];
          if (sm[j] && !last) {
            sample_major_columns(L, l == 0, in, ldin, N, out, ldout, (lo - base) * nr,
                                 std::min(L.out, (hi - base) * nr));
          } else {
            GemmArgs g = layer_args(L, N, in, ldin, out, ldout);
            g.trans_b = sm[j] && l > 0;  // the output layer of a sample-major job reads [N][in]
            layer_rows(L, g, (lo - base) * mr, std::min(L.out, (hi - base) * mr));
          }
        }
        base += nb;
      }
      if (l + 1 < layers) {
#pragma omp barrier
      }
    }
  }
}

}  // namespace

void PackedTower::pack(const Mlp& net) {
  const bool hw = net.precision == Precision::kBf16 && bf16_packed_hw();
  layers_.resize(static_cast<std::size_t>(net.num_layers()));
  for (int l = 0; l < net.num_layers(); ++l) {
    const LayerLayout& lay = net.layer(l);
    Layer& L = layers_[static_cast<std::size_t>(l)];
    L.in = lay.in;
    L.out = lay.out;
    L.act = lay.act;
    L.precision = net.precision;
    L.hw = hw;
    GemmArgs g;
    g.precision = net.precision;
    g.M = lay.out;
    g.K = lay.in;
    g.A = net.W(l);
    g.lda = lay.in;
    L.a.clear();
    L.a_hw.clear();
    if (hw) {
      L.a_hw.resize(bf16_hw_packed_a_words(lay.out, lay.in));
      bf16_hw_pack_a(g, L.a_hw.data());
    } else {
      L.a.resize(packed_a_size(lay.out, lay.in));
      pack_a_matrix(g, L.a.data(), true);
    }
    L.bias.assign(net.b(l), net.b(l) + lay.out);
    L.bt.clear();
    L.bt_hw.clear();
    if (l + 1 < net.num_layers() && lay.in <= gemm_max_packed_b_k()) {
      GemmArgs gb;  // op(B) = Wᵀ: B = W stored [out][in], read transposed
      gb.trans_b = true;
      gb.precision = net.precision;
      gb.N = lay.out;
      gb.K = lay.in;
      gb.B = net.W(l);
      gb.ldb = lay.in;
      if (hw) {
        L.bt_hw.resize(bf16_hw_packed_b_words(lay.out, lay.in));
        bf16_hw_pack_b(gb, L.bt_hw.data());
      } else {
        L.bt.resize(packed_b_size(lay.out, lay.in));
        pack_b_matrix(gb, L.bt.data());
      }
    }
  }
  transposable_ = net.num_layers() > 1;
  for (int l = 0; l + 1 < net.num_layers(); ++l) {
    const Layer& L = layers_[static_cast<std::size_t>(l)];
    transposable_ = transposable_ && !(L.bt.empty() && L.bt_hw.empty());
  }
  max_width_ = net.max_width();
  precision_ = net.precision;
  valid_ = true;
}

bool PackedTower::sample_major(int N) const {
  if (!transposable_ || N <= 0 || N > kPackedRowSplitMax) return false;
  const int mr = gemm_row_block(), nr = gemm_col_block();
  return (N + mr - 1) / mr * mr < (N + nr - 1) / nr * nr;
}

void PackedTower::infer(const float* X, int ldx, int N, float* Y, int ldy, int threads) const {
  const PackedJob j{this, X, ldx, Y, ldy};
  packed_infer_group(&j, 1, N, threads);
}

void packed_infer_group(const PackedJob* jobs, int count, int N, int threads) {
  require_positive(N, "packed_infer_group", "N");
  require_positive(count, "packed_infer_group", "count");
  require_ptr(jobs, "packed_infer_group", "jobs");
  require(threads >= 0, "packed_infer_group", "threads must be >= 0");
  for (int j = 0; j < count; ++j) check_job("packed_infer_group", jobs[j], N);
  const int t = threads > 0 ? threads : omp_get_max_threads();
  if (t > 1 && N >= kPackedColumnSplitMin * t && N <= kPackedRowSplitMax) {
    // columns split over the threads (boundaries on 16 samples), each thread all layers of all jobs
    // for its samples: one fork/join per call, no barriers
#pragma omp parallel num_threads(t)
    {
      const int nt = omp_get_num_threads(), id = omp_get_thread_num();
      const int c0 = std::min(N, round_up(static_cast<int>(static_cast<long>(N) * id / nt), 16));
      const int c1 =
          id + 1 == nt ? N : std::min(N, round_up(static_cast<int>(static_cast<long>(N) * (id + 1) / nt), 16));
      if (c0 < c1) {
        std::vector<PackedJob> mine(jobs, jobs + count);
        for (PackedJob& j : mine) {
          j.X += c0;
          j.Y += c0;
        }
        infer_rows(mine.data(), count, c1 - c0, 1);
      }
    }
  } else if (t > 1 && count >= t && N <= kPackedRowSplitMax) {
    // whole jobs split over the threads (each thread streams only its own towers' weights): one
    // fork/join per call, no barriers
#pragma omp parallel num_threads(t)
    {
      const int nt = omp_get_num_threads(), id = omp_get_thread_num();
      const int j0 = count * id / nt, j1 = count * (id + 1) / nt;
      if (j0 < j1) infer_rows(jobs + j0, j1 - j0, N, 1);
    }
  } else if (N <= kPackedRowSplitMax) {
    infer_rows(jobs, count, N, t);
  } else {
    for (int j = 0; j < count; ++j) infer_tiled(*jobs[j].tower, jobs[j].X, jobs[j].ldx, N, jobs[j].Y, jobs[j].ldy, t);
  }
}

}  // namespace ir2l::kernels
