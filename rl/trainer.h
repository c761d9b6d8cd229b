// One training phase end to end (SPEC §8): builds the agent (fresh or from checkpoints), runs the
// updates (rollout, PPO update, evaluation episode, progress row, atomic checkpoint), then the
// final evaluation. Run folder: config.toml (resolved), run.json (git revision, threads),
// progress.csv, checkpoint.bin (latest), best.bin (best evaluation), final_eval.json.
#pragma once

#include <string>

#include "rl/agent.h"
#include "rl/evaluate.h"
#include "rl/train_config.h"

namespace ir2l::rl {

struct TrainOptions {
  std::string out_dir;
  bool resume = false;
  bool overwrite = false;
  std::string git_revision = "unknown";
  std::string label;  // prefix of status lines
};

struct TrainResult {
  EvalResult final_eval;
  RunCounters counters;
};

// the agent a config starts from: fresh networks, or the checkpoints it names (checked)
Agent build_agent(const TrainConfig& cfg);

// validates everything before touching the output folder; throws ConfigError / CheckpointError /
// OutputError (bad input) or std::runtime_error (divergence: the last good checkpoint is kept)
TrainResult train(TrainConfig cfg, const TrainOptions& opt);

// `phase` runs with the same config in memory only (tests): no folder, no evaluation
RunCounters train_in_memory(const TrainConfig& cfg, Agent& agent, RunState& state, int updates);

}  // namespace ir2l::rl
