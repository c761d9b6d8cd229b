// ir2l bench's HDF5 logging figures: a rollout with and without io::RolloutWriter recording every
// transition, and the writer's rate against a plain sequential write of as many bytes.
#pragma once

#include <string>

#include "apps/bench_report.h"

namespace ir2l::apps {

struct LoggingBenchArgs {
  int threads = 2, worlds = 2048, steps = 200, repeats = 3;
  std::string dir;  // where the files go; empty: the system's temporary folder
};

// three figures (group logging, keys hdf5_logged_steps_per_s_<policy>) and report.meta's
// hdf5_logging object (the workload and the plain write's rate)
void add_logging_figures(const LoggingBenchArgs& a, BenchReport& report);

}  // namespace ir2l::apps
