#include "kernels/gaussian_head.h"

#include <cmath>
#include <numbers>
#include <string>

#include "common/philox.h"
#include "kernels/check.h"
#include "kernels/reduce.h"

namespace ir2l::kernels {
namespace {

constexpr float kHalfLog2Pi = 0.918938533204672742f;  // ½ ln(2π)

}  // namespace

void check_gaussian_head(const char* fn, const float* mean, int ldm, const float* logstd, const float* actions, int lda,
                         int A, int N) {
  require_positive(A, fn, "A (action dims)");
  require_positive(N, fn, "N (samples)");
  require_matrix(mean, A, N, ldm, fn, "mean");
  require_ptr(logstd, fn, "logstd");
  require_matrix(actions, A, N, lda, fn, "actions");
}

void gaussian_noise(const NoiseKey& key, std::uint32_t sample, int A, float* eps) {
  CounterRng rng(key.seed, sample, key.step, key.stream);
  for (int j = 0; j < A; j += 2) {
    const float u1 = rng.uniform(), u2 = rng.uniform();
    const float r = std::sqrt(-2.0f * std::log(1.0f - u1));
    const float th = 2.0f * std::numbers::pi_v<float> * u2;
    eps[j] = r * std::cos(th);
    if (j + 1 < A) eps[j + 1] = r * std::sin(th);
  }
}

void gaussian_sample(const float* mean, int ldm, const float* logstd, int A, int N, const NoiseKey& key, float* actions,
                     int lda) {
  const char* fn = "gaussian_sample";
  require_positive(A, fn, "A (action dims)");
  require(A <= 64, fn, "A (action dims) must be <= 64");
  require_positive(N, fn, "N (samples)");
  require_matrix(mean, A, N, ldm, fn, "mean");
  require_ptr(logstd, fn, "logstd");
  require_matrix(actions, A, N, lda, fn, "actions");
  float sigma[64];
  for (int j = 0; j < A; ++j) sigma[j] = std::exp(logstd[j]);
#pragma omp parallel for schedule(static) if (N > 4096)
  for (int n = 0; n < N; ++n) {
    float eps[64];
    gaussian_noise(key, key.first_sample + static_cast<std::uint32_t>(n), A, eps);
    for (int j = 0; j < A; ++j)
      actions[static_cast<long>(j) * lda + n] = mean[static_cast<long>(j) * ldm + n] + sigma[j] * eps[j];
  }
}

void gaussian_log_prob(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A, int N,
                       float* logp) {
  check_gaussian_head("gaussian_log_prob", mean, ldm, logstd, actions, lda, A, N);
  require_ptr(logp, "gaussian_log_prob", "logp");
  float c = 0.0f;
  for (int j = 0; j < A; ++j) c += logstd[j] + kHalfLog2Pi;
  for (int n = 0; n < N; ++n) logp[n] = -c;
  for (int j = 0; j < A; ++j) {
    const float inv2var = 0.5f * std::exp(-2.0f * logstd[j]);
    const float* m = mean + static_cast<long>(j) * ldm;
    const float* a = actions + static_cast<long>(j) * lda;
#pragma omp simd
    for (int n = 0; n < N; ++n) {
      const float d = a[n] - m[n];
      logp[n] -= d * d * inv2var;
    }
  }
}

void gaussian_log_prob_plain(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A,
                             int N, float* logp) {
  check_gaussian_head("gaussian_log_prob_plain", mean, ldm, logstd, actions, lda, A, N);
  require_ptr(logp, "gaussian_log_prob_plain", "logp");
  for (int n = 0; n < N; ++n) {
    double s = 0.0;
    for (int j = 0; j < A; ++j) {
      const double sd = std::exp(static_cast<double>(logstd[j]));
      const double d =
          static_cast<double>(actions[static_cast<long>(j) * lda + n]) - mean[static_cast<long>(j) * ldm + n];
      s += -d * d / (2.0 * sd * sd) - logstd[j] - 0.5 * std::log(2.0 * std::numbers::pi);
    }
    logp[n] = static_cast<float>(s);
  }
}

float gaussian_entropy(const float* logstd, int A) {
  require_ptr(logstd, "gaussian_entropy", "logstd");
  require_positive(A, "gaussian_entropy", "A (action dims)");
  float h = 0.0f;
  for (int j = 0; j < A; ++j) h += 0.5f + kHalfLog2Pi + logstd[j];
  return h;
}

void gaussian_log_prob_backward(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A,
                                int N, const float* dlogp, float* dmean, int ldd, float* dlogstd, bool accumulate) {
  const char* fn = "gaussian_log_prob_backward";
  check_gaussian_head(fn, mean, ldm, logstd, actions, lda, A, N);
  require_ptr(dlogp, fn, "dlogp");
  require_matrix(dmean, A, N, ldd, fn, "dmean");
  require_ptr(dlogstd, fn, "dlogstd");
  for (int j = 0; j < A; ++j) {
    const float ivar = std::exp(-2.0f * logstd[j]);
    const float* m = mean + static_cast<long>(j) * ldm;
    const float* a = actions + static_cast<long>(j) * lda;
    float* dm = dmean + static_cast<long>(j) * ldd;
    const double s = block_reduce(static_cast<std::size_t>(N), [&](std::size_t b, std::size_t e) {
      float part = 0.0f;
#pragma omp simd reduction(+ : part)
      for (std::size_t n = b; n < e; ++n) {
        const float d = a[n] - m[n];
        const float zd = d * ivar;
        dm[n] = dlogp[n] * zd;
        part += dlogp[n] * (d * zd - 1.0f);
      }
      return static_cast<double>(part);
    });
    dlogstd[j] = accumulate ? dlogstd[j] + static_cast<float>(s) : static_cast<float>(s);
  }
}

void gaussian_log_prob_backward_plain(const float* mean, int ldm, const float* logstd, const float* actions, int lda,
                                      int A, int N, const float* dlogp, float* dmean, int ldd, float* dlogstd,
                                      bool accumulate) {
  const char* fn = "gaussian_log_prob_backward_plain";
  check_gaussian_head(fn, mean, ldm, logstd, actions, lda, A, N);
  require_ptr(dlogp, fn, "dlogp");
  require_matrix(dmean, A, N, ldd, fn, "dmean");
  require_ptr(dlogstd, fn, "dlogstd");
  for (int j = 0; j < A; ++j) {
    const double var = std::exp(2.0 * logstd[j]);
    double s = 0.0;
    for (int n = 0; n < N; ++n) {
      const double d =
          static_cast<double>(actions[static_cast<long>(j) * lda + n]) - mean[static_cast<long>(j) * ldm + n];
      dmean[static_cast<long>(j) * ldd + n] = static_cast<float>(dlogp[n] * d / var);
      s += dlogp[n] * (d * d / var - 1.0);
    }
    dlogstd[j] = accumulate ? dlogstd[j] + static_cast<float>(s) : static_cast<float>(s);
  }
}

}  // namespace ir2l::kernels
