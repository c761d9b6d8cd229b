#include "kernels/simd_tanh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace ir2l::kernels {
namespace {

TEST(SimdTanh, MatchesStdTanhToStatedRelativeError) {
  std::vector<float> x;
  for (int i = -200000; i <= 200000; ++i) x.push_back(static_cast<float>(i) * 5e-5f);  // [-10, 10]
  for (float s = 1e-30f; s < 1.0f; s *= 1.7f) {
    x.push_back(s);
    x.push_back(-s);
  }
  x.push_back(0.55f);
  x.push_back(std::nextafter(0.55f, 0.0f));
  x.push_back(100.0f);
  x.push_back(-100.0f);
  std::vector<float> y = x;
  simd::tanh_inplace(y.data(), static_cast<int>(y.size()));
  double worst = 0;
  float at = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double ref = std::tanh(static_cast<double>(x[i]));
    const double rel = ref == 0.0 ? std::fabs(y[i]) : std::fabs((y[i] - ref) / ref);
    if (rel > worst) {
      worst = rel;
      at = x[i];
    }
  }
  std::printf("[ tanh ] max relative error vs tanh(double): %.3g at x = %.6g (isa %s)\n", worst, at, simd::kIsa);
  EXPECT_LT(worst, 1e-6);
  EXPECT_FLOAT_EQ(y[0], -1.0f);  // within 4 ulp
}

TEST(SimdTanh, OddAndTailHandled) {
  std::vector<float> a = {0.3f, -0.3f, 2.0f, -2.0f, 0.0f};
  simd::tanh_inplace(a.data(), 5);
  EXPECT_EQ(a[0], -a[1]);
  EXPECT_EQ(a[2], -a[3]);
  EXPECT_EQ(a[4], 0.0f);
}

}  // namespace
}  // namespace ir2l::kernels
