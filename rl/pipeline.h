// The whole experiment of MODEL.md §8 from one preset (data/experiments/*.toml):
//   phase1   policy on Task Goal (fixed buttons, no hazard penalty)            -> phase1/best.bin
//   phase2   instinct on Task Goal with the frozen Phase-1 policy, reward r_I  -> phase2/checkpoint.bin
//   pretrain policy on Task Goal (random buttons) with r~ − H_t·h (H_t = 1)     -> pretrain/checkpoint.bin
//   per target (buttons, push) and seed: ir2l (random policy + frozen instinct), random (policy
//   alone), pretrained (policy from pretrain), reward r* with the target's H_t.
// Independent runs go to `jobs` worker threads (each run single-threaded unless the preset says
// otherwise); a run folder with final_eval.json is reused, one with a checkpoint is resumed.
// Writes DIR/summary.json (per method and target: cumulative training collisions, final evaluation
// reward mean/median/quartiles over all evaluation episodes of all seeds, evaluation collisions,
// wall time).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rl/trainer.h"

namespace ir2l::rl {

struct PipelineOptions {
  std::string preset;  // a name (data/experiments/NAME.toml) or a file path
  std::string out_dir;
  bool overwrite = false;
  bool resume = false;
  std::string git_revision = "unknown";
  // optional: an observer for each run that trains (metrics.h5 ...), made in the run's worker
  // thread with the run folder; reused finished runs get none
  std::function<std::unique_ptr<TrainObserver>(const std::string& run_dir)> observer_factory;
};

// one run of the pipeline: a stage (method and target empty) or a transfer run
struct PipelineRun {
  std::string name, dir, method, target;
  std::uint64_t seed = 0;
};

// the file a preset name refers to (searched in ./data/experiments and the source tree)
std::string find_preset(const std::string& name);

// runs (or reuses) every run and writes DIR/summary.json; returns the runs
std::vector<PipelineRun> run_pipeline(const PipelineOptions& opt);

}  // namespace ir2l::rl
