#include "kernels/returns.h"

#include <algorithm>

#include "kernels/check.h"

namespace ir2l::kernels {
namespace {

void check(const char* fn, int T, int N, const float* r, const float* m, const float* v, const float* out) {
  require_positive(T, fn, "T (steps)");
  require_positive(N, fn, "N (envs)");
  require_ptr(r, fn, "rewards");
  require_ptr(m, fn, "masks");
  require_ptr(v, fn, "values");
  require_ptr(out, fn, "returns");
}

// envs [n0, n1)
void returns_block(const ReturnsConfig& c, int T, int N, int n0, int n1, const float* r, const float* m, const float* v,
                   float* R) {
  const long ld = N;
  const float g = c.gamma, gl = c.gamma * c.gae_lambda;
  if (!c.use_gae) {
    const float* next = v + T * ld;  // R_T = V(s_T)
    for (int t = T - 1; t >= 0; --t) {
      const float* rt = r + t * ld;
      const float* mt = m + (t + 1) * ld;
      float* Rt = R + t * ld;
#pragma omp simd
      for (int n = n0; n < n1; ++n) Rt[n] = rt[n] + g * mt[n] * next[n];
      next = Rt;
    }
  } else {
    float gae[256];
    for (int n0b = n0; n0b < n1; n0b += 256) {
      const int n1b = std::min(n1, n0b + 256);
      for (int n = n0b; n < n1b; ++n) gae[n - n0b] = 0.0f;
      for (int t = T - 1; t >= 0; --t) {
        const float* rt = r + t * ld;
        const float* mt = m + (t + 1) * ld;
        const float* vt = v + t * ld;
        const float* vn = v + (t + 1) * ld;
        float* Rt = R + t * ld;
#pragma omp simd
        for (int n = n0b; n < n1b; ++n) {
          const float delta = rt[n] + g * vn[n] * mt[n] - vt[n];
          gae[n - n0b] = delta + gl * mt[n] * gae[n - n0b];
          Rt[n] = gae[n - n0b] + vt[n];
        }
      }
    }
  }
}

}  // namespace

void compute_returns(const ReturnsConfig& c, int T, int N, const float* rewards, const float* masks,
                     const float* values, float* returns) {
  check("compute_returns", T, N, rewards, masks, values, returns);
  constexpr int kBlock = 256;
  const int blocks = (N + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static) if (blocks > 1 && static_cast <long>(T) * N > 65536)
  for (int b = 0; b < blocks; ++b)
    returns_block(c, T, N, b * kBlock, std::min(N, (b + 1) * kBlock), rewards, masks, values, returns);
}

void compute_returns_plain(const ReturnsConfig& c, int T, int N, const float* rewards, const float* masks,
                           const float* values, float* returns) {
  check("compute_returns_plain", T, N, rewards, masks, values, returns);
  for (int n = 0; n < N; ++n) {
    if (!c.use_gae) {
      float next = values[static_cast<long>(T) * N + n];
      for (int t = T - 1; t >= 0; --t) {
        const long i = static_cast<long>(t) * N + n;
        next = rewards[i] + c.gamma * masks[i + N] * next;
        returns[i] = next;
      }
    } else {
      float gae = 0.0f;
      for (int t = T - 1; t >= 0; --t) {
        const long i = static_cast<long>(t) * N + n;
        const float delta = rewards[i] + c.gamma * values[i + N] * masks[i + N] - values[i];
        gae = delta + c.gamma * c.gae_lambda * masks[i + N] * gae;
        returns[i] = gae + values[i];
      }
    }
  }
}

}  // namespace ir2l::kernels
