#include "kernels/gaussian_head.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "tests/kernels/test_util.h"

namespace ir2l::kernels {
namespace {

using test::random_vec;

TEST(GaussianHead, LogProbAndEntropyByHand) {
  // one dim, μ = 0.5, logstd = log 2, a = 1.5: −(1)²/(2·4) − ln2 − ½ln2π
  const float mean[1] = {0.5f}, logstd[1] = {std::log(2.0f)}, a[1] = {1.5f};
  float lp[1];
  gaussian_log_prob(mean, 1, logstd, a, 1, 1, 1, lp);
  const double expect = -0.125 - std::log(2.0) - 0.5 * std::log(2 * std::numbers::pi);
  EXPECT_NEAR(lp[0], expect, 1e-6);
  const float ls3[3] = {0.0f, std::log(0.7f), -1.0f};
  EXPECT_NEAR(gaussian_entropy(ls3, 3), 3 * (0.5 + 0.5 * std::log(2 * std::numbers::pi)) + std::log(0.7) - 1.0, 1e-6);
}

TEST(GaussianHead, LogProbFastMatchesPlain) {
  const int A = 3, N = 1000;
  auto mean = random_vec(static_cast<std::size_t>(A) * N, 1);
  auto act = random_vec(static_cast<std::size_t>(A) * N, 2, -2, 2);
  const float logstd[3] = {std::log(0.7f), 0.3f, -1.2f};
  AlignedVector<float> f(N), p(N);
  gaussian_log_prob(mean.data(), N, logstd, act.data(), N, A, N, f.data());
  gaussian_log_prob_plain(mean.data(), N, logstd, act.data(), N, A, N, p.data());
  const double e = test::max_rel_err(f.data(), p.data(), N);
  std::printf("[ gaussian log-prob fast vs plain(double) ] max rel err %.2e\n", e);
  EXPECT_LT(e, 1e-6);
}

// L = Σ_n w_n·logp_n as a function of μ and logstd: analytic vs FD in double
TEST(GaussianHead, BackwardMatchesFiniteDifferences) {
  const int A = 3, N = 11;
  auto mean = random_vec(static_cast<std::size_t>(A) * N, 3);
  auto act = random_vec(static_cast<std::size_t>(A) * N, 4, -2, 2);
  auto w = random_vec(static_cast<std::size_t>(N), 5);
  float logstd[3] = {std::log(0.7f), 0.2f, -0.5f};
  AlignedVector<float> dmean(mean.size()), dmean_p(mean.size());
  float dls[3], dls_p[3];
  gaussian_log_prob_backward(mean.data(), N, logstd, act.data(), N, A, N, w.data(), dmean.data(), N, dls);
  gaussian_log_prob_backward_plain(mean.data(), N, logstd, act.data(), N, A, N, w.data(), dmean_p.data(), N, dls_p);
  std::vector<double> m = test::to_double(mean.data(), mean.size());
  std::vector<double> ls(logstd, logstd + 3);
  auto loss = [&]() {
    double s = 0;
    for (int n = 0; n < N; ++n)
      for (int j = 0; j < A; ++j) {
        const double d = act[static_cast<std::size_t>(j) * N + n] - m[static_cast<std::size_t>(j) * N + n];
        s += w[static_cast<std::size_t>(n)] * (-d * d / (2 * std::exp(2 * ls[static_cast<std::size_t>(j)])) -
                                               ls[static_cast<std::size_t>(j)] - 0.5 * std::log(2 * std::numbers::pi));
      }
    return s;
  };
  auto fd = [&](std::vector<double>& v) { return test::central_difference(v, loss); };
  const auto gm = fd(m), gl = fd(ls);
  const double em = test::max_rel_err(dmean.data(), gm.data(), gm.size());
  const double el = test::max_rel_err(dls, gl.data(), 3);
  std::printf("[ gaussian backward vs FD ] dmean %.2e dlogstd %.2e\n", em, el);
  EXPECT_LT(em, 1e-5);
  EXPECT_LT(el, 1e-5);
  EXPECT_LT(test::max_rel_err(dmean.data(), dmean_p.data(), gm.size()), 1e-6);
  EXPECT_LT(test::max_rel_err(dls, dls_p, 3), 1e-5);
}

TEST(GaussianHead, SamplingIsKeyedAndStandardNormal) {
  const int A = 3, N = 20000;
  AlignedVector<float> mean(static_cast<std::size_t>(A) * N, 0.25f), a(mean.size());
  const float logstd[3] = {0.0f, std::log(0.7f), std::log(2.0f)};
  const NoiseKey key{77, 5, 4, 0};
  gaussian_sample(mean.data(), N, logstd, A, N, key, a.data(), N);
  for (int j = 0; j < A; ++j) {
    double s = 0, s2 = 0;
    for (int n = 0; n < N; ++n) {
      const double z = (a[static_cast<std::size_t>(j) * N + n] - 0.25) / std::exp(logstd[j]);
      s += z;
      s2 += z * z;
    }
    EXPECT_NEAR(s / N, 0.0, 0.03) << "dim " << j;
    EXPECT_NEAR(s2 / N, 1.0, 0.04) << "dim " << j;
  }
  // a split batch (samples 100.. drawn with first_sample = 100) gives the same numbers
  AlignedVector<float> b(static_cast<std::size_t>(A) * 50);
  gaussian_sample(mean.data(), N, logstd, A, 50, NoiseKey{77, 5, 4, 100}, b.data(), 50);
  for (int j = 0; j < A; ++j)
    EXPECT_TRUE(test::bit_equal(b.data() + j * 50, a.data() + static_cast<long>(j) * N + 100, 50));
  // another step counter gives other noise
  gaussian_sample(mean.data(), N, logstd, A, 50, NoiseKey{77, 6, 4, 100}, b.data(), 50);
  EXPECT_FALSE(test::bit_equal(b.data(), a.data() + 100, 50));
}

}  // namespace
}  // namespace ir2l::kernels
