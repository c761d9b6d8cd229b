// ir2l bench --precision bf16: the BF16 towers beside the FP32 figures of the same run, against the
// BF16 unit's own measured peak, and optionally one whole paper-scale update (216,000 samples).
#pragma once

#include <nlohmann/json.hpp>

namespace ir2l::apps {

struct Bf16BenchArgs {
  int threads = 2, batch = 4096, repeats = 5;
  bool paper_update = false;  // time one paper-scale update (24 x 9000 samples, 3x512) per precision
  double fp32_peak_gflops = 0;
};

// `fp32` holds the FP32 kernel entries of the same run (dense_512x512_tanh_samples_per_s, ...)
nlohmann::json bf16_figures(const Bf16BenchArgs& a, const nlohmann::json& fp32);
// the table lines of those figures
void print_bf16_figures(const nlohmann::json& bf16);

}  // namespace ir2l::apps
