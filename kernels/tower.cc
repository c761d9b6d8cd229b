#include "kernels/tower.h"

#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "kernels/bf16_gemm_hw.h"
#include "kernels/check.h"
#include "kernels/dense.h"
#include "kernels/gemm.h"
#include "kernels/tower_tiles.h"

namespace ir2l::kernels {
namespace {

void check_io(const char* fn, const Mlp& net, const float* X, int ldx, int N, const float* Y, int ldy) {
  require_positive(N, fn, "N");
  require_matrix(X, net.input_dim(), N, ldx, fn, "X");
  require_matrix(Y, net.output_dim(), N, ldy, fn, "Y");
}

using ForwardFn = void (*)(const float*, const float*, const DenseShape&, const float*, int, float*, int, Activation,
                           Precision);
using BackwardFn = void (*)(const float*, const DenseShape&, const float*, int, const float*, int, float*, int,
                            Activation, const DenseGrads&, Precision);

void forward_train(const char* fn, ForwardFn f, const Mlp& net, const float* X, int ldx, int N,
                   TowerActivations& acts) {
  require_positive(N, fn, "N");
  require_matrix(X, net.input_dim(), N, ldx, fn, "X");
  acts.resize(net, N);
  const float* in = X;
  int ldin = ldx;
  for (int l = 0; l < net.num_layers(); ++l) {
    const LayerLayout& L = net.layer(l);
    f(net.W(l), net.b(l), DenseShape{L.in, L.out, N}, in, ldin, acts.out(l), acts.ld(), L.act, net.precision);
    in = acts.out(l);
    ldin = acts.ld();
  }
}

void backward(const char* fn, BackwardFn f, Mlp& net, const float* X, int ldx, int N, TowerActivations& acts,
              const float* dOut, int ldd, bool accumulate) {
  require_positive(N, fn, "N");
  require(acts.batch() == N, fn, "acts were not produced by a forward over N samples");
  require_matrix(X, net.input_dim(), N, ldx, fn, "X");
  require_matrix(dOut, net.output_dim(), N, ldd, fn, "dOut");
  const int ld = acts.ld();
  int cur = 0;
  for (int i = 0; i < net.output_dim(); ++i)
    std::copy(dOut + static_cast<long>(i) * ldd, dOut + static_cast<long>(i) * ldd + N,
              acts.grad(cur) + static_cast<long>(i) * ld);
  for (int l = net.num_layers() - 1; l >= 0; --l) {
    const LayerLayout& L = net.layer(l);
    const float* in = l == 0 ? X : acts.out(l - 1);
    const int ldin = l == 0 ? ldx : ld;
    DenseGrads g;
    g.dW = net.dW(l);
    g.db = net.db(l);
    g.dX = l > 0 ? acts.grad(1 - cur) : nullptr;
    g.lddx = ld;
    g.accumulate = accumulate;
    f(net.W(l), DenseShape{L.in, L.out, N}, in, ldin, acts.out(l), ld, acts.grad(cur), ld, L.act, g, net.precision);
    cur = 1 - cur;
  }
}

}  // namespace

void TowerActivations::resize(const Mlp& net, int N) {
  n_ = N;
  ld_ = round_up(N, 16);
  outs_.resize(static_cast<std::size_t>(net.num_layers()));
  for (int l = 0; l < net.num_layers(); ++l) {
    const std::size_t need = static_cast<std::size_t>(net.layer(l).out) * ld_;
    if (outs_[static_cast<std::size_t>(l)].size() < need) outs_[static_cast<std::size_t>(l)].resize(need);
  }
  const std::size_t g = static_cast<std::size_t>(net.max_width()) * ld_;
  for (auto& b : grads_)
    if (b.size() < g) b.resize(g);
}

void tower_infer(const Mlp& net, const float* X, int ldx, int N, float* Y, int ldy) {
  check_io("tower_infer", net, X, ldx, N, Y, ldy);
  const int tiles = (N + kTowerTile - 1) / kTowerTile;
  const int L = net.num_layers();
  // BF16 on AVX512-BF16: W packed for the unit (kernels/bf16_gemm_hw.h), the same bits
  const bool hw = net.precision == Precision::kBf16 && bf16_packed_hw();
  // every layer's W packed once for all tiles (the calling thread's buffers)
  thread_local std::vector<AlignedVector<float>> packed;
  thread_local std::vector<AlignedVector<std::uint32_t>> packed_hw;
  if (packed.size() < static_cast<std::size_t>(L)) packed.resize(static_cast<std::size_t>(L));
  if (packed_hw.size() < static_cast<std::size_t>(L)) packed_hw.resize(static_cast<std::size_t>(L));
  std::vector<GemmArgs> layer_args(static_cast<std::size_t>(L));
  std::vector<const std::uint32_t*> layer_hw(static_cast<std::size_t>(L), nullptr);
  for (int l = 0; l < L; ++l) {
    const LayerLayout& lay = net.layer(l);
    GemmArgs& g = layer_args[static_cast<std::size_t>(l)];
    g.M = lay.out;
    g.K = lay.in;
    g.A = net.W(l);
    g.lda = lay.in;
    g.bias = net.b(l);
    g.act = lay.act;
    g.precision = net.precision;
    if (hw) {
      AlignedVector<std::uint32_t>& buf = packed_hw[static_cast<std::size_t>(l)];
      const std::size_t need = bf16_hw_packed_a_words(g.M, g.K);
      if (buf.size() < need) buf.resize(need);
      bf16_hw_pack_a(g, buf.data());
      layer_hw[static_cast<std::size_t>(l)] = buf.data();
      continue;
    }
    AlignedVector<float>& buf = packed[static_cast<std::size_t>(l)];
    const std::size_t need = packed_a_size(g.M, g.K);
    if (buf.size() < need) buf.resize(need);
    // a single tile runs in this thread: pack here too (a fork/join per layer costs more than it saves
    // at small batches on a loaded machine; the packed panels are the same either way)
    pack_a_matrix(g, buf.data(), tiles > 1);
    g.packed_a = buf.data();
  }
  infer_in_tiles(N, L, net.max_width(), omp_get_max_threads(), X, ldx, Y, ldy,
                 [&](int l, int n, const float* in, int ldin, float* out, int ldout) {
                   GemmArgs g = layer_args[static_cast<std::size_t>(l)];
                   g.N = n;
                   g.B = in;
                   g.ldb = ldin;
                   g.C = out;
                   g.ldc = ldout;
                   if (hw)
                     bf16_hw_gemm_rows(g, layer_hw[static_cast<std::size_t>(l)], 0, g.M);
                   else
                     gemm(g, false);
                 });
}

void tower_infer_plain(const Mlp& net, const float* X, int ldx, int N, float* Y, int ldy) {
  check_io("tower_infer_plain", net, X, ldx, N, Y, ldy);
  AlignedVector<float> a, b;
  const float* in = X;
  int ldin = ldx;
  for (int l = 0; l < net.num_layers(); ++l) {
    const LayerLayout& lay = net.layer(l);
    const bool last = l + 1 == net.num_layers();
    AlignedVector<float>& o = l % 2 ? b : a;
    if (!last) o.resize(static_cast<std::size_t>(lay.out) * N);
    float* out = last ? Y : o.data();
    const int ldout = last ? ldy : N;
    dense_forward_plain(net.W(l), net.b(l), DenseShape{lay.in, lay.out, N}, in, ldin, out, ldout, lay.act,
                        net.precision);
    in = out;
    ldin = ldout;
  }
}

void tower_forward_train(const Mlp& net, const float* X, int ldx, int N, TowerActivations& acts) {
  forward_train("tower_forward_train", dense_forward, net, X, ldx, N, acts);
}
void tower_forward_train_plain(const Mlp& net, const float* X, int ldx, int N, TowerActivations& acts) {
  forward_train("tower_forward_train_plain", dense_forward_plain, net, X, ldx, N, acts);
}
void tower_backward(Mlp& net, const float* X, int ldx, int N, TowerActivations& acts, const float* dOut, int ldd,
                    bool accumulate) {
  backward("tower_backward", dense_backward, net, X, ldx, N, acts, dOut, ldd, accumulate);
}
void tower_backward_plain(Mlp& net, const float* X, int ldx, int N, TowerActivations& acts, const float* dOut, int ldd,
                          bool accumulate) {
  backward("tower_backward_plain", dense_backward_plain, net, X, ldx, N, acts, dOut, ldd, accumulate);
}

}  // namespace ir2l::kernels
