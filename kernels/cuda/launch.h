// The GPU kernels of kernels/cuda behind plain launcher functions (no CUDA types, C++17): the host
// code (blas.cc, dense.cc, ...) checks arguments and computes coefficients, these only launch on
// `stream` (a cudaStream_t, null = default stream). Internal to ir2l_kernels_cuda.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ir2l::kernels::cuda::launch {

// Y[h][n] = act(Y[h][n] + b[h]), act = tanh when `tanh_act`
void bias_act(float* Y, int ldy, int H, int N, const float* b, bool tanh_act, void* stream);
// dZ = dY ⊙ (1 − Y²) in place when tanh_act; db[h] (+)= Σ_n dZ[h][n] (one block per row, fixed order)
void dz_db(const float* Y, int ldy, float* dY, int lddy, int H, int N, bool tanh_act, float* db, bool accumulate,
           void* stream);
// dst[r][n] = src[r][n] for r < rows, n < N
void copy_rows(const float* src, int lds, float* dst, int ldd, int rows, int N, void* stream);

// torch.optim.Adam's element update with precomputed step_size = lr / (1 − β1^t), sqrt_bc2 = √(1 − β2^t)
void adam(float* p, const float* g, float* m, float* v, std::size_t n, float beta1, float beta2, float eps,
          float step_size, float sqrt_bc2, void* stream);

// logp[n] = Σ_j −(a−μ)²·exp(−2 logstd_j)/2 − (Σ_j logstd_j + ½ln 2π)
void gaussian_log_prob(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A, int N,
                       float* logp, void* stream);
// dmean[j][n] = dlogp[n]·(a−μ)/σ², dlogstd[j] (+)= Σ_n dlogp[n]·((a−μ)²/σ² − 1) (one block per j)
void gaussian_log_prob_backward(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A,
                                int N, const float* dlogp, float* dmean, int ldd, float* dlogstd, bool accumulate,
                                void* stream);
// *out = Σ_j (½ + ½ln 2π + logstd_j)
void gaussian_entropy(const float* logstd, int A, float* out, void* stream);
// x[i] += s for i < n
void add_scalar(float* x, int n, float s, void* stream);

// the PPO loss terms of MODEL.md §7 per sample (kernels/ppo_loss.cc's float twin): dlogp, dvalue (either
// may be null) and per-block sums of (surrogate, value loss, clipped, kl) in double: partials[4·blocks]
struct PpoArgs {
  float clip, value_coef;
  bool clipped_value;
  int B;
  const float *logp_new, *logp_old, *adv, *value, *value_old, *ret;
};
int ppo_blocks(int B);
void ppo_terms(const PpoArgs& a, float* dlogp, float* dvalue, double* partials, void* stream);

// per-block Σ x² in double over n elements: partials[blocks(n)]
int sum_squares_blocks(std::size_t n);
void sum_squares(const float* x, std::size_t n, double* partials, void* stream);
// x[i] *= s
void scale(float* x, std::size_t n, float s, void* stream);

}  // namespace ir2l::kernels::cuda::launch
