// ir2l bench --precision bf16: the BF16 towers beside the FP32 figures of the same run, against the
// BF16 unit's own measured peak, and optionally one whole paper-scale update (216,000 samples).
#pragma once

#include "apps/bench_report.h"

namespace ir2l::apps {

struct Bf16BenchArgs {
  int threads = 2, batch = 4096, repeats = 5;
  bool paper_update = false;  // time one paper-scale update (24 x 9000 samples, 3x512) per precision
  double fp32_peak_gflops = 0;
};

// adds the BF16 figures to `report` (group bf16, keys bf16_<fp32 key>) and the BF16 unit's values to
// report.meta["bf16"]; the report holds the FP32 kernel figures of the same run
// (dense_512x512_tanh_samples_per_s, ...), the twin of each BF16 figure in the CSV and the text
void add_bf16_figures(const Bf16BenchArgs& a, BenchReport& report);

}  // namespace ir2l::apps
