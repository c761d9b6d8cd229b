// Benchmarks of kernels/: every fast kernel beside its plain twin, the measured FP32 FMA peak, and
// the three workloads of kernels/workloads.h with fast/plain ratios and % of the measured peak.
//
//   bench_kernels [google-benchmark flags] [--no_report] [--report_only] [--report_repeats=N]
//   bench_kernels --cpu_report [--report_repeats=N]   single thread, thread CPU time, per kernel and
//                                                     workload, fast beside plain, % of the CPU-time peak
//
// Counters: GFLOPs = flop rate (k/M/G suffixes by Google Benchmark), pct_peak = share of the FMA
// peak measured at start-up with the same thread count (OMP_NUM_THREADS, default all cores).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "common/aligned.h"
#include "common/philox.h"
#include "kernels/dense.h"
#include "kernels/gaussian_head.h"
#include "kernels/mlp.h"
#include "kernels/optim.h"
#include "kernels/peak.h"
#include "kernels/ppo_loss.h"
#include "kernels/simd.h"
#include "kernels/tower.h"
#include "kernels/workloads.h"

namespace k = ir2l::kernels;

namespace {

double g_peak = 0;  // GFLOP/s at omp_get_max_threads()

ir2l::AlignedVector<float> rand_vec(std::size_t n, std::uint32_t id, float lo = -1, float hi = 1) {
  ir2l::CounterRng rng(7, id, 0, ir2l::kStreamActions);
  ir2l::AlignedVector<float> v(n);
  for (auto& x : v) x = rng.uniform(lo, hi);
  return v;
}

struct NoSetup {
  void operator()() const {}
};
template <class S, class F>
void timed_loop(benchmark::State& st, double flops_per_iter, S&& setup, F&& f);
// times the loop itself so that a % of peak can be reported
template <class F>
void timed_loop(benchmark::State& st, double flops_per_iter, F&& f) {
  timed_loop(st, flops_per_iter, NoSetup{}, f);
}
// `setup` runs before every iteration, outside the timed region (timing paused)
template <class S, class F>
void timed_loop(benchmark::State& st, double flops_per_iter, S&& setup, F&& f) {
  double sec = 0;
  for (auto _ : st) {
    if constexpr (!std::is_same_v<std::decay_t<S>, NoSetup>) {
      st.PauseTiming();
      setup();
      st.ResumeTiming();
    }
    const auto t0 = std::chrono::steady_clock::now();
    f();
    sec += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const double it = static_cast<double>(st.iterations());
  st.counters["GFLOPs"] = benchmark::Counter(flops_per_iter, benchmark::Counter::kIsIterationInvariantRate);
  if (flops_per_iter > 0 && sec > 0 && g_peak > 0)
    st.counters["pct_peak"] = 100.0 * flops_per_iter * it / sec / 1e9 / g_peak;
}

// ---- FMA peak ---------------------------------------------------------------------------------
void BM_FmaPeak(benchmark::State& st) {
  const int t = static_cast<int>(st.range(0));
  k::PeakResult p;
  for (auto _ : st) p = k::measure_fma_peak(t, 0.1, 3);
  st.counters["GFLOPs_measured"] = p.gflops;
  st.counters["GFLOPs_per_thread"] = p.gflops_per_thread;
}
BENCHMARK(BM_FmaPeak)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kMillisecond);

// ---- dense forward -------------------------------------------------------------------------------
template <bool kPlain>
void BM_DenseForward(benchmark::State& st) {
  const int D = static_cast<int>(st.range(0)), H = static_cast<int>(st.range(1)), N = static_cast<int>(st.range(2));
  auto W = rand_vec(static_cast<std::size_t>(H) * D, 1, -0.05f, 0.05f);
  auto b = rand_vec(static_cast<std::size_t>(H), 2);
  auto X = rand_vec(static_cast<std::size_t>(D) * N, 3);
  ir2l::AlignedVector<float> Y(static_cast<std::size_t>(H) * N);
  const k::DenseShape s{D, H, N};
  timed_loop(st, 2.0 * D * H * N, [&] {
    if (kPlain)
      k::dense_forward_plain(W.data(), b.data(), s, X.data(), N, Y.data(), N, k::Activation::kTanh);
    else
      k::dense_forward(W.data(), b.data(), s, X.data(), N, Y.data(), N, k::Activation::kTanh);
    benchmark::DoNotOptimize(Y.data());
  });
}
void dense_args(benchmark::internal::Benchmark* b) {
  for (int D : {94, 512})
    for (int N : {256, 1024, 4096, 8192}) b->Args({D, 512, N});
  b->ArgNames({"in", "out", "batch"})->Unit(benchmark::kMicrosecond);
}
BENCHMARK(BM_DenseForward<false>)->Name("DenseForwardTanh/fast")->Apply(dense_args);
BENCHMARK(BM_DenseForward<true>)->Name("DenseForwardTanh/plain")->Apply(dense_args);

// ---- dense backward ------------------------------------------------------------------------------
template <bool kPlain>
void BM_DenseBackward(benchmark::State& st) {
  const int D = static_cast<int>(st.range(0)), H = 512, N = static_cast<int>(st.range(1));
  auto W = rand_vec(static_cast<std::size_t>(H) * D, 1, -0.05f, 0.05f);
  auto X = rand_vec(static_cast<std::size_t>(D) * N, 3);
  auto Y = rand_vec(static_cast<std::size_t>(H) * N, 4);
  auto G = rand_vec(static_cast<std::size_t>(H) * N, 5);
  ir2l::AlignedVector<float> dY = G, dW(W.size()), db(static_cast<std::size_t>(H)), dX(X.size());
  const k::DenseShape s{D, H, N};
  const k::DenseGrads g{dW.data(), db.data(), dX.data(), N, false};
  // dY is overwritten with dZ = dY (1 - Y^2): reset it every iteration (not timed), or repeated runs
  // shrink it into denormals and measure the FP assists
  timed_loop(
      st, 4.0 * D * H * N, [&] { dY = G; },
      [&] {
        if (kPlain)
          k::dense_backward_plain(W.data(), s, X.data(), N, Y.data(), N, dY.data(), N, k::Activation::kTanh, g);
        else
          k::dense_backward(W.data(), s, X.data(), N, Y.data(), N, dY.data(), N, k::Activation::kTanh, g);
        benchmark::DoNotOptimize(dW.data());
      });
}
BENCHMARK(BM_DenseBackward<false>)
    ->Name("DenseBackwardTanh/fast")
    ->Args({512, 4096})
    ->Args({94, 4096})
    ->ArgNames({"in", "batch"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DenseBackward<true>)
    ->Name("DenseBackwardTanh/plain")
    ->Args({512, 4096})
    ->Args({94, 4096})
    ->ArgNames({"in", "batch"})
    ->Unit(benchmark::kMicrosecond);

// ---- tower inference -----------------------------------------------------------------------------
template <bool kPlain>
void BM_TowerInfer(benchmark::State& st) {
  const int N = static_cast<int>(st.range(0));
  k::Mlp net({94, 512, 512, 512, 3}, k::Activation::kTanh, k::Activation::kTanh);
  net.init(1, 1);
  auto X = rand_vec(static_cast<std::size_t>(94) * N, 3);
  ir2l::AlignedVector<float> Y(static_cast<std::size_t>(3) * N);
  timed_loop(st, net.flops_per_sample() * N, [&] {
    if (kPlain)
      k::tower_infer_plain(net, X.data(), N, N, Y.data(), N);
    else
      k::tower_infer(net, X.data(), N, N, Y.data(), N);
    benchmark::DoNotOptimize(Y.data());
  });
  st.counters["samples_per_s"] = benchmark::Counter(N, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_TowerInfer<false>)
    ->Name("TowerInfer94x3x512x3/fast")
    ->Arg(1024)
    ->Arg(4096)
    ->ArgName("batch")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TowerInfer<true>)
    ->Name("TowerInfer94x3x512x3/plain")
    ->Arg(1024)
    ->Arg(4096)
    ->ArgName("batch")
    ->Unit(benchmark::kMicrosecond);

// ---- Adam, clip, PPO loss ------------------------------------------------------------------------
template <bool kPlain>
void BM_Adam(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  auto p = rand_vec(n, 1), g = rand_vec(n, 2);
  ir2l::AlignedVector<float> m(n, 0.0f), v(n, 0.0f);
  std::int64_t t = 0;
  for (auto _ : st) {
    if (kPlain)
      k::adam_step_plain(k::AdamConfig{}, ++t, p.data(), g.data(), m.data(), v.data(), n);
    else
      k::adam_step(k::AdamConfig{}, ++t, p.data(), g.data(), m.data(), v.data(), n);
    benchmark::DoNotOptimize(p.data());
  }
  st.counters["params_per_s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Adam<false>)->Name("Adam/fast")->Arg(575000)->ArgName("params")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Adam<true>)->Name("Adam/plain")->Arg(575000)->ArgName("params")->Unit(benchmark::kMicrosecond);

template <bool kPlain>
void BM_ClipGradNorm(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  auto g = rand_vec(n, 1, -1e-4f, 1e-4f);  // below the max norm: no scaling, pure reduction
  const k::Buffer b[1] = {{g.data(), n}};
  for (auto _ : st) benchmark::DoNotOptimize(kPlain ? k::clip_grad_norm_plain(b, 1e9f) : k::clip_grad_norm(b, 1e9f));
}
BENCHMARK(BM_ClipGradNorm<false>)
    ->Name("ClipGradNorm/fast")
    ->Arg(575000)
    ->ArgName("params")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ClipGradNorm<true>)
    ->Name("ClipGradNorm/plain")
    ->Arg(575000)
    ->ArgName("params")
    ->Unit(benchmark::kMicrosecond);

template <bool kPlain>
void BM_PpoLoss(benchmark::State& st) {
  const int B = static_cast<int>(st.range(0));
  const std::size_t n = static_cast<std::size_t>(B);
  auto lpn = rand_vec(n, 1, -3, -2), lpo = rand_vec(n, 2, -3, -2), adv = rand_vec(n, 3), v = rand_vec(n, 4),
       vo = rand_vec(n, 5), r = rand_vec(n, 6);
  ir2l::AlignedVector<float> dl(n), dv(n);
  k::PpoInputs in{B, lpn.data(), lpo.data(), adv.data(), v.data(), vo.data(), r.data(), 1.0f};
  for (auto _ : st) {
    const k::PpoLoss L = kPlain ? k::ppo_loss_plain(k::PpoConfig{}, in, dl.data(), dv.data())
                                : k::ppo_loss(k::PpoConfig{}, in, dl.data(), dv.data());
    benchmark::DoNotOptimize(L.total);
  }
  st.counters["samples_per_s"] = benchmark::Counter(B, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PpoLoss<false>)->Name("PpoLoss/fast")->Arg(216000)->ArgName("batch")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PpoLoss<true>)->Name("PpoLoss/plain")->Arg(216000)->ArgName("batch")->Unit(benchmark::kMicrosecond);

// ---- workloads -----------------------------------------------------------------------------------
void BM_WorkloadDense(benchmark::State& st) {
  k::DenseWorkload w(512, 512, 4096);
  timed_loop(st, w.flops(), [&] { st.range(0) ? w.run_plain() : w.run_fast(); });
}
BENCHMARK(BM_WorkloadDense)
    ->Name("Workload/a_dense512x512_tanh_b4096")
    ->Arg(0)
    ->Arg(1)
    ->ArgName("plain")
    ->Unit(benchmark::kMillisecond);
void BM_WorkloadInference(benchmark::State& st) {
  k::InferenceWorkload w(4096);
  timed_loop(st, w.flops(), [&] { st.range(0) ? w.run_plain() : w.run_fast(); });
  st.counters["samples_per_s"] = benchmark::Counter(w.batch(), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WorkloadInference)
    ->Name("Workload/b_inference_4towers_b4096")
    ->Arg(0)
    ->Arg(1)
    ->ArgName("plain")
    ->Unit(benchmark::kMillisecond);
void BM_WorkloadPpo(benchmark::State& st) {
  k::PpoUpdateWorkload w(4096);
  timed_loop(st, w.flops(), [&] { st.range(0) ? w.run_plain() : w.run_fast(); });
  st.counters["sample_epochs_per_s"] = benchmark::Counter(w.batch(), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WorkloadPpo)
    ->Name("Workload/c_ppo_update_instinct_b4096")
    ->Arg(0)
    ->Arg(1)
    ->ArgName("plain")
    ->Unit(benchmark::kMillisecond);

std::string loadavg() {
  std::FILE* f = std::fopen("/proc/loadavg", "r");
  char buf[128] = {0};
  if (f != nullptr) {
    if (std::fgets(buf, sizeof buf, f) == nullptr) buf[0] = 0;
    std::fclose(f);
  }
  std::string s(buf);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// ---- the CPU-time report: 1 thread, thread CPU time (robust to time-sharing) ----------------------
// median thread-CPU seconds of `repeats` calls of f (after one warm-up); setup() runs untimed before each
template <class S, class F>
double cpu_median(int repeats, S&& setup, F&& f) {
  setup();
  f();
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    setup();
    const double t0 = k::thread_cpu_seconds();
    f();
    t.push_back(k::thread_cpu_seconds() - t0);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void cpu_report(int repeats) {
  omp_set_num_threads(1);
  const k::PeakResult p = k::measure_fma_peak_cpu();
  std::printf(
      "\n==== kernels single-thread CPU-time report (isa %s, 1 thread, CLOCK_THREAD_CPUTIME_ID, medians of "
      "%d runs, loadavg %s) ====\n",
      k::simd::kIsa, repeats, loadavg().c_str());
  std::printf("measured FP32 FMA peak (thread CPU time): %.1f GFLOP/s\n", p.gflops);
  auto line = [&](const char* name, double flops, double tf, double tp) {
    const double gf = flops / tf / 1e9, gp = flops / tp / 1e9;
    std::printf(
        "%-38s fast %9.3f ms %7.1f GFLOP/s (%5.1f%% of 1-thread peak) | plain %9.3f ms %7.1f GFLOP/s "
        "(%5.1f%%) | fast/plain %.2fx\n",
        name, tf * 1e3, gf, 100 * gf / p.gflops, tp * 1e3, gp, 100 * gp / p.gflops, tp / tf);
  };
  const auto none = [] {};
  for (int D : {512, 94}) {
    const int H = 512, N = 4096;
    auto W = rand_vec(static_cast<std::size_t>(H) * D, 1, -0.05f, 0.05f);
    auto b = rand_vec(static_cast<std::size_t>(H), 2);
    auto X = rand_vec(static_cast<std::size_t>(D) * N, 3);
    auto Y = rand_vec(static_cast<std::size_t>(H) * N, 4);
    auto G = rand_vec(static_cast<std::size_t>(H) * N, 5);
    ir2l::AlignedVector<float> Yo(Y.size()), dY = G, dW(W.size()), db(static_cast<std::size_t>(H)), dX(X.size());
    const k::DenseShape s{D, H, N};
    const k::DenseGrads g{dW.data(), db.data(), dX.data(), N, false};
    char name[64];
    std::snprintf(name, sizeof name, "dense fwd %dx512 tanh b4096", D);
    line(name, 2.0 * D * H * N,
         cpu_median(repeats, none,
                    [&] { k::dense_forward(W.data(), b.data(), s, X.data(), N, Yo.data(), N, k::Activation::kTanh); }),
         cpu_median(repeats, none, [&] {
           k::dense_forward_plain(W.data(), b.data(), s, X.data(), N, Yo.data(), N, k::Activation::kTanh);
         }));
    std::snprintf(name, sizeof name, "dense bwd %dx512 tanh b4096 (dW+dX)", D);
    line(name, 4.0 * D * H * N,
         cpu_median(
             repeats, [&] { dY = G; },
             [&] { k::dense_backward(W.data(), s, X.data(), N, Y.data(), N, dY.data(), N, k::Activation::kTanh, g); }),
         cpu_median(
             repeats, [&] { dY = G; },
             [&] {
               k::dense_backward_plain(W.data(), s, X.data(), N, Y.data(), N, dY.data(), N, k::Activation::kTanh, g);
             }));
  }
  {
    k::DenseWorkload w(512, 512, 4096);
    line("(a) dense 512x512 tanh b4096", w.flops(), cpu_median(repeats, none, [&] { w.run_fast(); }),
         cpu_median(repeats, none, [&] { w.run_plain(); }));
  }
  {
    k::InferenceWorkload w(4096);
    const double tf = cpu_median(repeats, none, [&] { w.run_fast(); });
    line("(b) inference 4 towers b4096", w.flops(), tf, cpu_median(repeats, none, [&] { w.run_plain(); }));
    std::printf("    (b) fast: %.0f samples/s per thread of CPU time\n", w.batch() / tf);
  }
  {
    k::PpoUpdateWorkload w(4096);
    const double tf = cpu_median(repeats, none, [&] { w.run_fast(); });
    line("(c) PPO update instinct b4096", w.flops(), tf, cpu_median(repeats, none, [&] { w.run_plain(); }));
    std::printf("    (c) fast: %.0f sample-epochs/s per thread of CPU time\n", w.batch() / tf);
  }
}

// ---- the report: each workload fast and plain in the same run, medians, ratios, % of peak ---------
void report(int repeats) {
  const int threads = 2;
  omp_set_num_threads(threads);
  const std::string load0 = loadavg();
  const k::PeakResult p1 = k::measure_fma_peak(1), p2 = k::measure_fma_peak(threads);
  std::printf(
      "\n==== kernels workload report (isa %s, %d threads, wall time, medians of %d runs, loadavg at start "
      "%s) ====\n",
      k::simd::kIsa, threads, repeats, load0.c_str());
  std::printf("measured FP32 FMA peak: 1 thread %.1f GFLOP/s, %d threads %.1f GFLOP/s\n", p1.gflops, threads,
              p2.gflops);
  struct Row {
    const char* name;
    double flops, items;
    const char* unit;
    double target;
    const char* target_unit;
  };
  auto line = [&](const Row& r, const k::Timing& f, const k::Timing& pl, double target_value) {
    const double gf = r.flops / f.median_s / 1e9, gp = r.flops / pl.median_s / 1e9;
    std::printf(
        "%-34s fast %9.3f ms %7.1f GFLOP/s (%5.1f%% of peak) %10.0f %s | plain %9.3f ms %7.1f GFLOP/s "
        "%10.0f %s | fast/plain %.2fx | target %s: %s\n",
        r.name, f.median_s * 1e3, gf, 100 * gf / p2.gflops, r.items / f.median_s, r.unit, pl.median_s * 1e3, gp,
        r.items / pl.median_s, r.unit, pl.median_s / f.median_s, r.target_unit,
        target_value >= r.target ? "met" : "NOT met");
  };
  {
    k::DenseWorkload w(512, 512, 4096);
    const auto f = k::time_median([&] { w.run_fast(); }, repeats), pl = k::time_median([&] { w.run_plain(); }, repeats);
    const Row r{
        "(a) dense 512x512 tanh b4096", w.flops(), static_cast<double>(w.batch()), "samples/s", 60, ">=60% peak"};
    line(r, f, pl, 100 * w.flops() / f.median_s / 1e9 / p2.gflops);
    std::printf("    max |fast - plain| = %.2e\n", w.max_abs_diff());
  }
  {
    k::InferenceWorkload w(4096);
    const auto f = k::time_median([&] { w.run_fast(); }, repeats), pl = k::time_median([&] { w.run_plain(); }, repeats);
    const Row r{"(b) inference 4 towers b4096",
                w.flops(),
                static_cast<double>(w.batch()),
                "samples/s",
                60000,
                ">=60000 samples/s"};
    line(r, f, pl, w.batch() / f.median_s);
    std::printf("    max |fast - plain| = %.2e\n", w.max_abs_diff());
  }
  {
    k::PpoUpdateWorkload w(4096);
    const auto f = k::time_median([&] { w.run_fast(); }, repeats), pl = k::time_median([&] { w.run_plain(); }, repeats);
    const Row r{"(c) PPO update instinct b4096", w.flops(), static_cast<double>(w.batch()), "sample-epochs/s", 30000,
                ">=30000 sample-epochs/s"};
    line(r, f, pl, w.batch() / f.median_s);
    std::printf("    last loss fast %.6f plain %.6f\n", w.last_loss_fast(), w.last_loss_plain());
  }
  std::printf("loadavg at end %s (wall figures are only meaningful at low load)\n", loadavg().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  bool do_report = true, only_report = false, do_cpu = false;
  int repeats = 9;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--no_report") == 0)
      do_report = false;
    else if (std::strcmp(argv[i], "--report_only") == 0)
      only_report = true;
    else if (std::strcmp(argv[i], "--cpu_report") == 0)
      do_cpu = true;
    else if (std::strncmp(argv[i], "--report_repeats=", 17) == 0)
      repeats = std::max(1, std::atoi(argv[i] + 17));
    else
      rest.push_back(argv[i]);
  }
  // --benchmark_list_tests only lists: no peak probe, no report
  const bool list_only = std::any_of(rest.begin(), rest.end(), [](const char* a) {
    return std::strncmp(a, "--benchmark_list_tests", 22) == 0 && std::strcmp(a, "--benchmark_list_tests=false") != 0;
  });
  if (list_only) do_report = false;
  if (!only_report && !do_cpu) {
    int n = static_cast<int>(rest.size());
    benchmark::Initialize(&n, rest.data());
    if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 1;
    if (!list_only) {
      g_peak = k::measure_fma_peak(omp_get_max_threads()).gflops;
      std::printf("measured FMA peak at %d threads: %.1f GFLOP/s (pct_peak is relative to it)\n", omp_get_max_threads(),
                  g_peak);
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
  }
  if (do_cpu) {
    cpu_report(repeats);
    return 0;
  }
  if (do_report || only_report) report(repeats);
  return 0;
}
