// One training phase end to end (MODEL.md §8): builds the agent (fresh or from checkpoints), runs the
// updates (rollout, PPO update, evaluation episode, progress row, atomic checkpoint), then the
// final evaluation. Run folder: config.toml (resolved), run.json (git revision, threads),
// progress.csv, checkpoint.bin (latest), best.bin (best evaluation), final_eval.json; an observer
// (TrainObserver) sees every update's metrics row and, on request, the rollout's env steps.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "rl/agent.h"
#include "rl/evaluate.h"
#include "rl/rollout_observer.h"
#include "rl/train_config.h"

namespace ir2l::rl {

// What a run reports while it trains (apps/ records it: metrics.h5, rollout files). Called in the
// training thread; an observer only reads, so an observed run computes what an unobserved one does.
class TrainObserver {
 public:
  virtual ~TrainObserver() = default;
  // once, after the run folder and progress.csv are ready: `done_updates` is 0 for a new run, the
  // checkpoint's update count on resume (progress.csv holds exactly that many rows)
  virtual void start(const std::string& run_dir, int done_updates) = 0;
  // an observer for the env steps of update `update`'s rollout (1-based), or null to not watch it
  virtual RolloutObserver* rollout_observer(int update) = 0;
  // after each update, with the row as appended to progress.csv (the file's columns: a resumed run
  // keeps those it started with, rl/progress_log.h), before the checkpoint of that update is written
  virtual void update_done(int update, const std::vector<double>& row) = 0;
};

struct TrainOptions {
  std::string out_dir;
  bool resume = false;
  bool overwrite = false;
  std::string git_revision = "unknown";
  std::string label;                  // prefix of status lines
  TrainObserver* observer = nullptr;  // optional; must outlive train()
  // a time limit: the first update that ends past it is the last (its checkpoint written); the run
  // then stops unfinished (no final evaluation, TrainResult::stopped) and --resume continues it with
  // the results of an uninterrupted run. A stop request (rl/stop_request.h) does the same at once.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

struct TrainResult {
  EvalResult final_eval;  // empty when stopped
  RunCounters counters;
  bool stopped = false;  // stopped at TrainOptions::deadline or on a stop request before its last update
};

// the agent a config starts from: fresh networks, or the checkpoints it names (checked)
Agent build_agent(const TrainConfig& cfg);

// validates everything before touching the output folder; throws ConfigError / CheckpointError /
// OutputError (bad input) or std::runtime_error (divergence: the last good checkpoint is kept)
TrainResult train(TrainConfig cfg, const TrainOptions& opt);

// `phase` runs with the same config in memory only (tests): no folder, no evaluation
RunCounters train_in_memory(const TrainConfig& cfg, Agent& agent, RunState& state, int updates);

}  // namespace ir2l::rl
