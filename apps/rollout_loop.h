// The rollout loop behind `ir2l rollout` and the logging figure of `ir2l bench`: N worlds stepped
// by uniform random actions or by the agent of a checkpoint, every transition optionally handed to
// a RolloutWriter (HDF5), or to a RecordedRollout (the same file plus the group `scene`).
#pragma once

#include <cstdint>
#include <string>

#include "io/recorded_rollout.h"
#include "io/rollout_writer.h"
#include "rl/agent.h"
#include "rl/train_config.h"
#include "sim/task_params.h"

namespace ir2l::apps {

// the agent of a checkpoint with its stored config
struct LoadedAgent {
  rl::Agent agent;
  rl::RunState state;
  rl::TrainConfig cfg;
};
// loads a checkpoint and its config (threads: the OpenMP threads of the networks)
LoadedAgent load_agent(const std::string& checkpoint, int threads);

struct RolloutLoopOptions {
  int worlds = 0;
  int steps = 1000;   // batch steps (when episodes == 0)
  int episodes = 0;   // > 0: until every world completed this many episodes
  uint64_t seed = 0;  // layouts, random actions, the policy's noise
  int threads = 1;
  bool plain = false;   // the plain step (sim's scalar twin) instead of the fast one
  bool sample = false;  // with an agent: draw the policy action from its Gaussian
};

struct RolloutLoopStats {
  double env_seconds = 0;  // inside BatchEnv::step only
  double wall = 0;         // the whole loop (actions, step, recording, bookkeeping)
  double total_reward = 0, total_cost = 0, samples = 0;
  long episodes = 0;
  int batch_steps = 0;
};

// where the transitions go (at most one of the two; both null: no recording). begin() .. finish()
// are called by the loop.
struct RolloutRecording {
  io::RolloutWriter* writer = nullptr;      // the rollout file alone, written in place
  io::RecordedRollout* recorded = nullptr;  // with the scene, written as <path>.part and renamed
  bool active() const { return writer != nullptr || recorded != nullptr; }
};

// agent: null for uniform random actions in [-1, 1]^2 from each world's action stream
RolloutLoopStats run_rollout_loop(const RolloutLoopOptions& o, const sim::TaskParams& params, const LoadedAgent* agent,
                                  const RolloutRecording& rec);

}  // namespace ir2l::apps
