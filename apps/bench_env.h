// ir2l bench's simulator figures: env steps/s of each task, the fast step beside its plain twin,
// and the fraction of the measured memory bandwidth that the step's bytes use.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "apps/bench_report.h"
#include "sim/task_params.h"

namespace ir2l::apps {

struct EnvBenchArgs {
  int threads = 2, worlds = 16384, env_steps = 1000, repeats = 5;  // the plain twin: repeats / 2 (at least 1)
  double bandwidth_gbytes_per_s = 0;                               // the limit, measured by the caller
};

// one figure per task (group env, key env_steps_per_s_<name>) and report.meta's env_steps_per_s
// object (present with no task too)
void add_env_figures(const EnvBenchArgs& a, const std::vector<std::pair<std::string, sim::Task>>& tasks,
                     BenchReport& report);

}  // namespace ir2l::apps
