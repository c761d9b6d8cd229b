// Helpers for the GPU parity tests: the skip when no CUDA device is present, random fills and the
// relative error measure of the kernels tests.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "common/philox.h"
#include "kernels/cuda/device_buffer.h"

namespace ir2l::cuda_test {

// every GPU test starts with this: skipped (not failed) on a machine without a usable device
#define IR2L_REQUIRE_GPU()                                                        \
  do {                                                                            \
    std::string why_;                                                             \
    if (!::ir2l::kernels::cuda::cuda_device_available(&why_))                     \
      GTEST_SKIP() << "no CUDA device (" << why_ << "): GPU parity test skipped"; \
  } while (0)

inline std::vector<float> random_vec(std::size_t n, std::uint32_t id, float lo = -1.0f, float hi = 1.0f) {
  CounterRng rng(4242, id, 0, kStreamActions);
  std::vector<float> v(n);
  for (auto& x : v) x = rng.uniform(lo, hi);
  return v;
}

// max |a − b| / max(max |b|, floor) over n elements
template <class A, class B>
double max_rel_err(const A& a, const B& b, std::size_t n, double floor = 1e-30) {
  double m = 0, s = floor;
  for (std::size_t i = 0; i < n; ++i) {
    m = std::max(m, std::fabs(static_cast<double>(a[i]) - static_cast<double>(b[i])));
    s = std::max(s, std::fabs(static_cast<double>(b[i])));
  }
  return m / s;
}

}  // namespace ir2l::cuda_test
