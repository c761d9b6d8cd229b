#include "kernels/peak.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <vector>

#include "kernels/check.h"
#include "kernels/simd.h"

namespace ir2l::kernels {
namespace {

using namespace simd;
constexpr int kChains = 12;

// iters x kChains x kVW FMAs; returns a value that depends on every chain
__attribute__((noipa)) float fma_chains(long iters, float seed) {
  V acc[kChains];
  for (int c = 0; c < kChains; ++c) acc[c] = vset1(seed + 0.001f * static_cast<float>(c));
  const V m = vset1(0.999999f), a = vset1(1e-6f);
  for (long i = 0; i < iters; ++i) {
#pragma GCC unroll 12
    for (int c = 0; c < kChains; ++c) acc[c] = vfma(acc[c], m, a);
  }
  V s = acc[0];
  for (int c = 1; c < kChains; ++c) s = vadd(s, acc[c]);
  return vsum(s);
}

double run_once(int threads, long iters) {
  std::vector<float> sink(static_cast<std::size_t>(threads), 0.0f);
  const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    sink[static_cast<std::size_t>(t)] = fma_chains(iters, 1.0f + 0.01f * static_cast<float>(t));
  }
  const auto t1 = std::chrono::steady_clock::now();
  volatile float keep = sink[0];
  (void)keep;
  const double sec = std::chrono::duration<double>(t1 - t0).count();
  return 2.0 * kChains * kVW * static_cast<double>(iters) * threads / sec / 1e9;
}

}  // namespace

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

PeakResult measure_fma_peak_cpu(double seconds, int repeats) {
  require_positive(repeats, "measure_fma_peak_cpu", "repeats");
  long iters = 1 << 20;
  for (;;) {
    const double t0 = thread_cpu_seconds();
    volatile float r = fma_chains(iters, 1.0f);
    (void)r;
    const double s = thread_cpu_seconds() - t0;
    if (s > 0.02) {
      iters = static_cast<long>(static_cast<double>(iters) * seconds / s) + 1;
      break;
    }
    iters *= 4;
  }
  std::vector<double> g;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = thread_cpu_seconds();
    volatile float x = fma_chains(iters, 1.0f + 0.01f * static_cast<float>(r));
    (void)x;
    g.push_back(2.0 * kChains * kVW * static_cast<double>(iters) / (thread_cpu_seconds() - t0) / 1e9);
  }
  std::sort(g.begin(), g.end());
  PeakResult p;
  p.threads = 1;
  p.gflops = g[g.size() / 2];
  p.gflops_per_thread = p.gflops;
  p.lowest_gflops = g.front();
  p.highest_gflops = g.back();
  return p;
}

ProbeRange calibrated_probe(const std::function<double(long)>& run, long start_iters, double seconds, int repeats) {
  require_positive(repeats, "calibrated_probe", "repeats");
  long iters = std::max(1L, start_iters);
  for (;;) {
    const auto t0 = std::chrono::steady_clock::now();
    run(iters);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (s > 0.02) {
      iters = static_cast<long>(static_cast<double>(iters) * seconds / s) + 1;
      break;
    }
    iters *= 4;
  }
  std::vector<double> g;
  for (int r = 0; r < repeats; ++r) g.push_back(run(iters));
  std::sort(g.begin(), g.end());
  return {g[g.size() / 2], g.front(), g.back()};
}

double calibrated_median(const std::function<double(long)>& run, long start_iters, double seconds, int repeats) {
  return calibrated_probe(run, start_iters, seconds, repeats).median;
}

std::string probe_disagreement(const std::string& limit, double lowest, double highest, const std::string& unit,
                               double tolerance) {
  if (!(lowest > 0) || highest <= lowest * (1.0 + tolerance)) return "";
  char b[320];
  std::snprintf(b, sizeof b,
                "the %s's repeats range %.4g-%.4g %s (the fastest %.2fx the slowest): the cores were shared or "
                "their clock changed while it was measured, so fractions of it are uncertain by as much",
                limit.c_str(), lowest, highest, unit.c_str(), highest / lowest);
  return b;
}

PeakResult measure_fma_peak(int threads, double seconds, int repeats) {
  require_positive(threads, "measure_fma_peak", "threads");
  require_positive(repeats, "measure_fma_peak", "repeats");
  PeakResult p;
  p.threads = threads;
  const ProbeRange r =
      calibrated_probe([&](long iters) { return run_once(threads, iters); }, 1 << 20, seconds, repeats);
  p.gflops = r.median;
  p.gflops_per_thread = p.gflops / threads;
  p.lowest_gflops = r.lowest;
  p.highest_gflops = r.highest;
  return p;
}

}  // namespace ir2l::kernels
