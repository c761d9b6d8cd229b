// Measured FP32 FMA peak of this machine: each thread runs independent FMA chains held in registers
// (12 vector accumulators of simd::kVW lanes), so the figure is what the cores actually sustain at the
// clock they run at, not a datasheet number.
#pragma once

#include <functional>
#include <string>

namespace ir2l::kernels {

struct PeakResult {
  int threads = 0;
  double gflops = 0;  // all threads together (1 FMA = 2 flops); the median of the repeats
  double gflops_per_thread = 0;
  double lowest_gflops = 0, highest_gflops = 0;  // the slowest and the fastest repeat
};

// a probe's repeats: their median, slowest and fastest rate
struct ProbeRange {
  double median = 0, lowest = 0, highest = 0;
};

// runs for about `seconds` per repeat, `repeats` repeats, returns the median
PeakResult measure_fma_peak(int threads, double seconds = 0.2, int repeats = 5);

// the same on the calling thread only, timed with its CPU clock (CLOCK_THREAD_CPUTIME_ID): robust to
// other processes time-sharing the core, so it is the reference for single-thread CPU-time figures
PeakResult measure_fma_peak_cpu(double seconds = 0.2, int repeats = 5);

// the median of `repeats` calls of run(iters) (each returns its own rate), iters grown from
// `start_iters` until one call takes about `seconds` of wall time (the probes of the units' peaks)
double calibrated_median(const std::function<double(long)>& run, long start_iters, double seconds, int repeats);
// the same with the slowest and the fastest call beside the median
ProbeRange calibrated_probe(const std::function<double(long)>& run, long start_iters, double seconds, int repeats);

// a warning where a limit's repeats disagree, the fastest more than `tolerance` above the slowest:
// the cores were shared or their clock moved while it was measured, so every fraction of that limit
// is uncertain by as much; "" where they agree
std::string probe_disagreement(const std::string& limit, double lowest, double highest, const std::string& unit,
                               double tolerance = 0.10);

// CPU time of the calling thread in seconds (CLOCK_THREAD_CPUTIME_ID)
double thread_cpu_seconds();

}  // namespace ir2l::kernels
