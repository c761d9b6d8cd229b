// Diagonal Gaussian head with a state-independent log-std vector (MODEL.md §4, DiagGaussian):
//   μ[A][N] = tanh(head output) (the head layer's Tanh), σ_j = exp(logstd_j), no clamping.
// Layout: [dim][sample], leading dimensions >= N.
#pragma once

#include <cstdint>

namespace ir2l::kernels {

// a[j][n] = μ[j][n] + σ_j·ε, ε ~ N(0,1) by Box–Muller from CounterRng(seed, first_sample + n, step,
// stream): dims taken in pairs (u1, u2) -> (r cos 2πu2, r sin 2πu2), r = sqrt(−2 ln(1 − u1)).
// A sample's noise depends only on (seed, sample index, step, stream): any thread count, any split.
struct NoiseKey {
  std::uint64_t seed = 0;
  std::uint32_t step = 0;
  std::uint32_t stream = 0;
  std::uint32_t first_sample = 0;
};
void gaussian_sample(const float* mean, int ldm, const float* logstd, int A, int N, const NoiseKey& key, float* actions,
                     int lda);
// the standard normal ε[j] of one sample (A <= 64), as used by gaussian_sample
void gaussian_noise(const NoiseKey& key, std::uint32_t sample, int A, float* eps);

// logp[n] = Σ_j −(a−μ)²/(2σ²) − logstd_j − ½ln(2π)
// the argument checks of the log-prob kernels (and of their CUDA twins): throws
// std::invalid_argument naming `fn`
void check_gaussian_head(const char* fn, const float* mean, int ldm, const float* logstd, const float* actions, int lda,
                         int A, int N);
void gaussian_log_prob(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A, int N,
                       float* logp);
void gaussian_log_prob_plain(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A,
                             int N, float* logp);

// entropy of one sample: Σ_j (½ + ½ln(2π) + logstd_j) (the same for every sample); d/dlogstd_j = 1
float gaussian_entropy(const float* logstd, int A);

// Given dL/dlogp[n]: dmean[j][n] = dlogp[n]·(a−μ)/σ²  (ldd >= N, overwritten), and
// dlogstd[j] (+)= Σ_n dlogp[n]·((a−μ)²/σ² − 1) in a fixed block order (accumulate adds).
void gaussian_log_prob_backward(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A,
                                int N, const float* dlogp, float* dmean, int ldd, float* dlogstd,
                                bool accumulate = false);
void gaussian_log_prob_backward_plain(const float* mean, int ldm, const float* logstd, const float* actions, int lda,
                                      int A, int N, const float* dlogp, float* dmean, int ldd, float* dlogstd,
                                      bool accumulate = false);

}  // namespace ir2l::kernels
