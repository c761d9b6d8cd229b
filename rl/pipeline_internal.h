// The parts of `ir2l pipeline` (rl/pipeline.h) shared by its files: rl/pipeline_jobs.cc (the
// experiment's runs and the --only / --shard selection), rl/pipeline_folder.cc (whether a folder
// holds this experiment), rl/pipeline_summary.cc (summary.json), rl/pipeline.cc (PipelineSession,
// run_pipeline). Not for use outside them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rl/experiment_preset.h"
#include "rl/pipeline.h"
#include "rl/train_config.h"

namespace ir2l::rl::pipeline_detail {
namespace fs = std::filesystem;
using nlohmann::json;

// one run of the experiment: a stage (method "") or a transfer run
struct RunJob {
  std::string name, dir, selector;
  TrainConfig cfg;
  std::vector<int> deps;
  std::string method, target;  // transfer runs only
  std::uint64_t seed = 0;
  std::string reads;  // the file of this run that later runs start from ("" for transfer runs)
  // state
  bool selected = false, trained = false;
  json final_eval;
};

// ---- the runs (rl/pipeline_jobs.cc)

// every run of the experiment, in the order the pool starts them: the stages, then the transfer
// runs (seed-major; interleaved methods let random runs fill workers while the stages finish)
std::vector<RunJob> make_jobs(const ExperimentPreset& preset, const fs::path& out);
// checks every run's config before anything is written (checkpoints of stages may not exist yet)
void validate_jobs(std::vector<RunJob>& jobs, const std::string& preset_path);
// --only selectors and --shard: marks the selected jobs
void select_jobs(std::vector<RunJob>& jobs, const PipelineOptions& opt, const ExperimentPreset& preset);
// parallel runs: --jobs, else the preset's jobs, else the cores over the threads of one run
int default_jobs(const PipelineOptions& opt, const ExperimentPreset& preset, const std::vector<RunJob>& jobs);
// the run has its final_eval.json
bool finished(const RunJob& j);

// ---- the folder (rl/pipeline_folder.cc)

// a run folder's config against the experiment's: the first differing key, "" if none
std::string folder_difference(const RunJob& j, std::string* there, std::string* here);
// the one-line error for a finished run folder of another experiment (folder_difference's key)
[[noreturn]] void throw_foreign(const RunJob& j, const std::string& key, const std::string& there,
                                const std::string& here, const std::string& preset_path);
// the resolved experiment: [pipeline] keys and every run's resolved config (pipeline.json)
json resolved_doc(const ExperimentPreset& p, const std::vector<RunJob>& jobs);
// --resume and subsets continue only the experiment the folder holds: the resolved configuration
// (not the preset's text: comments, jobs and threads may differ) must be the same. One extension is
// allowed: the preset may list methods the folder lacks (e.g. "lagrangian", added later); their runs
// (and the stages they need) are new, every run the folder has must still match. Returns the folder's
// pipeline.json widened to this experiment when it was extended, else null.
json check_same_experiment(const fs::path& out, const std::string& out_dir, const ExperimentPreset& preset,
                           const std::vector<RunJob>& jobs);

// ---- the summary (rl/pipeline_summary.cc)

// reads every run's final_eval.json into its job and writes OUT/summary.json; returns its path
std::string write_summary(std::vector<RunJob>& jobs, const ExperimentPreset& preset, const fs::path& out,
                          const PipelineOptions& opt, double wall_s);

}  // namespace ir2l::rl::pipeline_detail
