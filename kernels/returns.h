// Returns over a rollout stored time-major [T][N] (N envs, row t contiguous over envs).
//   rewards[T][N]; masks[T+1][N] (masks[t+1][n] = 0 when env n was done after step t);
//   values[T+1][N] (values[T] = V(s_T), the bootstrap); returns[T][N].
// Discounted (MODEL.md §7, default): R_T = V(s_T), R_t = r_t + γ·mask_{t+1}·R_{t+1}.
// GAE(λ) (off by default): δ_t = r_t + γ·V_{t+1}·mask_{t+1} − V_t, g_t = δ_t + γλ·mask_{t+1}·g_{t+1},
// R_t = g_t + V_t (ikostrikov storage.py, proper time limits off).
// Fast: SIMD over envs, OpenMP over env blocks (exact: each env's recursion is unchanged);
// plain twin: scalar loops.
#pragma once

namespace ir2l::kernels {

struct ReturnsConfig {
  float gamma = 0.99f;
  bool use_gae = false;
  float gae_lambda = 0.95f;
};

void compute_returns(const ReturnsConfig& c, int T, int N, const float* rewards, const float* masks,
                     const float* values, float* returns);
void compute_returns_plain(const ReturnsConfig& c, int T, int N, const float* rewards, const float* masks,
                           const float* values, float* returns);

}  // namespace ir2l::kernels
