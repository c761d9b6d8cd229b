// Helpers for the kernels tests: random fills, error measures, and a tiny double-precision reference
// of the dense tower used for finite differences.
#pragma once

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "common/aligned.h"
#include "common/philox.h"
#include "kernels/mlp.h"

namespace ir2l::kernels::test {

inline AlignedVector<float> random_vec(std::size_t n, std::uint32_t id, float lo = -1.0f, float hi = 1.0f) {
  CounterRng rng(12345, id, 0, kStreamActions);
  AlignedVector<float> v(n);
  for (auto& x : v) x = rng.uniform(lo, hi);
  return v;
}

// max |a − b| / max(max |b|, floor)
inline double max_rel_err(const float* a, const float* b, std::size_t n, double floor = 1e-30) {
  double m = 0, s = floor;
  for (std::size_t i = 0; i < n; ++i) {
    m = std::max(m, std::fabs(static_cast<double>(a[i]) - b[i]));
    s = std::max(s, std::fabs(static_cast<double>(b[i])));
  }
  return m / s;
}
inline double max_rel_err(const float* a, const double* b, std::size_t n, double floor = 1e-30) {
  double m = 0, s = floor;
  for (std::size_t i = 0; i < n; ++i) {
    m = std::max(m, std::fabs(static_cast<double>(a[i]) - b[i]));
    s = std::max(s, std::fabs(b[i]));
  }
  return m / s;
}

inline bool bit_equal(const float* a, const float* b, std::size_t n) {
  return std::memcmp(a, b, n * sizeof(float)) == 0;
}

// d loss / d v[i] for every i by central differences of step h (loss() reads v; v is restored)
template <class Loss>
std::vector<double> central_difference(std::vector<double>& v, const Loss& loss, double h = 1e-6) {
  std::vector<double> g(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double o = v[i];
    v[i] = o + h;
    const double lp = loss();
    v[i] = o - h;
    const double lm = loss();
    v[i] = o;
    g[i] = (lp - lm) / (2 * h);
  }
  return g;
}

// runs f with 1 and then 2 OpenMP threads; restores the previous setting
template <class F>
void with_threads(int t, F&& f) {
  const int old = omp_get_max_threads();
  omp_set_num_threads(t);
  f();
  omp_set_num_threads(old);
}

// ---- double-precision reference -----------------------------------------------------------------
// Y[H][N] = act(W·X + b), X[D][N] dense (ld = N)
inline std::vector<double> ref_dense(const double* W, const double* b, int H, int D, int N, const double* X,
                                     bool tanh_act) {
  std::vector<double> Y(static_cast<std::size_t>(H) * N);
  for (int i = 0; i < H; ++i)
    for (int n = 0; n < N; ++n) {
      double s = b[i];
      for (int k = 0; k < D; ++k) s += W[i * D + k] * X[k * N + n];
      Y[static_cast<std::size_t>(i) * N + n] = tanh_act ? std::tanh(s) : s;
    }
  return Y;
}

// forward of a tower with parameters `p` (double copy of net.params), X[in][N]
inline std::vector<double> ref_tower(const Mlp& net, const std::vector<double>& p, const std::vector<double>& X,
                                     int N) {
  std::vector<double> a = X;
  for (int l = 0; l < net.num_layers(); ++l) {
    const LayerLayout& L = net.layer(l);
    a = ref_dense(p.data() + L.w, p.data() + L.b, L.out, L.in, N, a.data(), L.act == Activation::kTanh);
  }
  return a;
}

inline std::vector<double> to_double(const float* x, std::size_t n) { return std::vector<double>(x, x + n); }

}  // namespace ir2l::kernels::test
