#include "apps/bench_bf16.h"

#include "apps/bench_training.h"

#include <string>
#include <utility>

#include "kernels/bf16.h"
#include "kernels/bf16_gemm_hw.h"
#include "kernels/workloads.h"
#include "rl/trainer.h"

namespace ir2l::apps {
namespace {

using nlohmann::json;

// one paper-scale update (24 worlds x 9000 steps = 216,000 samples, 3x512, Task Goal policy):
// rollout + PPO update, in the given precision and layout; seconds
double paper_update_seconds(const Bf16BenchArgs& a, const char* precision, const char* layout) {
  rl::TrainConfig cfg = bench_train_config(a.threads);
  cfg.precision = precision;
  cfg.rollout_layout = layout;
  return time_training(cfg, 1).seconds;
}

}  // namespace

void add_bf16_figures(const Bf16BenchArgs& a, BenchReport& report) {
  const kernels::Bf16Path path = kernels::bf16_active_path();
  json& out = report.meta["bf16"];
  out["path"] = kernels::bf16_path_name(path);
  json avail = json::array();
  for (auto p : {kernels::Bf16Path::kEmulated, kernels::Bf16Path::kAvx512Bf16, kernels::Bf16Path::kAmx})
    if (kernels::bf16_path_available(p)) avail.push_back(kernels::bf16_path_name(p));
  out["paths_available"] = avail;
  bench_progress(std::string("BF16 unit peak (") + kernels::bf16_path_name(path) + ")");
  const double unit = kernels::bf16_unit_peak_gflops(path, a.threads);
  // the emulation runs on the FP32 FMA units: its limit is their peak
  const double peak = path == kernels::Bf16Path::kEmulated ? a.fp32_peak_gflops : unit;
  out["peak_gflops"] = peak;
  out["peak_source"] = path == kernels::Bf16Path::kEmulated ? "fp32_fma_peak" : "bf16_unit_probe";

  auto entry = [&](const char* key, const char* label, auto& workload) {
    bench_progress(std::string(label) + ", bf16");
    const kernels::Timing fast = kernels::time_median([&] { workload.run_fast(); }, a.repeats);
    bench_progress(std::string(label) + ", bf16 plain twin");
    const kernels::Timing plain = kernels::time_median([&] { workload.run_plain(); }, 1);
    const double rate = workload.batch() / fast.median_s, fp = report.at(key).fast;
    const double gflops = workload.flops() / fast.median_s / 1e9;
    // fast = bf16, plain = fp32 of the same run (the bf16 plain twin is a further value), the limit
    // the BF16 peak
    Figure f = make_figure(FigureGroup::bf16, std::string("bf16_") + key, {"bf16", key}, rate, fp,
                           peak > 0 ? gflops / peak : 0.0, std::string("bf16_peak_") + kernels::bf16_path_name(path),
                           "fraction_of_peak", key);
    f.plain_name = "fp32";
    f.ratio_name = "ratio_to_fp32";
    f.extra = {{"plain", workload.batch() / plain.median_s}, {"gflops", gflops}};
    f.ratio_digits = 2;
    report.add(std::move(f));
  };
  {
    kernels::DenseWorkload w(512, 512, a.batch, 1, kernels::Precision::kBf16);
    entry("dense_512x512_tanh_samples_per_s", "dense 512x512 + tanh", w);
  }
  {
    kernels::InferenceWorkload w(a.batch, 1, kernels::Precision::kBf16);
    entry("inference_samples_per_s", "IR2L inference (four towers)", w);
  }
  {
    kernels::PpoUpdateWorkload w(a.batch, 1, kernels::Precision::kBf16);
    entry("ppo_update_sample_epochs_per_s", "PPO update (instinct actor + critic)", w);
  }
  if (a.paper_update) {
    json p;
    bench_progress("one paper-scale update, fp32, paper layout (24 x 9000)");
    p["fp32_paper_s"] = paper_update_seconds(a, "fp32", "paper");
    bench_progress("one paper-scale update, bf16, wide layout (216 x 1000)");
    p["bf16_wide_s"] = paper_update_seconds(a, "bf16", "wide");
    p["samples"] = 216000;
    p["ratio"] = p["fp32_paper_s"].get<double>() / p["bf16_wide_s"].get<double>();
    out["paper_update"] = p;
  }
}

}  // namespace ir2l::apps
