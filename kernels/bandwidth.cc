#include "kernels/bandwidth.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "common/aligned.h"

namespace ir2l::kernels {

BandwidthResult measure_memory_bandwidth(int threads, double array_mib, int repeats) {
  const auto n = static_cast<std::ptrdiff_t>(array_mib * 1024 * 1024 / sizeof(float));
  AlignedVector<float> a(static_cast<size_t>(n)), b(static_cast<size_t>(n)), c(static_cast<size_t>(n));
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::ptrdiff_t i = 0; i < n; ++i) {  // first touch by the threads that use the pages
    a[static_cast<size_t>(i)] = 0.0f;
    b[static_cast<size_t>(i)] = 1.0f;
    c[static_cast<size_t>(i)] = 2.0f;
  }
  std::vector<double> seconds;
  const float s = 0.5f;
  for (int r = 0; r <= repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::ptrdiff_t i = 0; i < n; ++i)
      a[static_cast<size_t>(i)] = b[static_cast<size_t>(i)] + s * c[static_cast<size_t>(i)];
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r > 0) seconds.push_back(dt);  // the first run warms up
  }
  std::sort(seconds.begin(), seconds.end());
  const double median = seconds[seconds.size() / 2];
  BandwidthResult out;
  out.threads = threads;
  out.array_mib = array_mib;
  const double bytes = 3.0 * static_cast<double>(n) * sizeof(float);
  out.gbytes_per_s = bytes / median / 1e9;
  out.lowest_gbytes_per_s = bytes / seconds.back() / 1e9;
  out.highest_gbytes_per_s = bytes / seconds.front() / 1e9;
  return out;
}

}  // namespace ir2l::kernels
