// A timed in-memory training run for `ir2l bench` (the end-to-end figures and --paper-update):
// Task Goal, no evaluation, the caller's sizes, precision and layout.
#pragma once

#include <chrono>

#include "rl/trainer.h"

namespace ir2l::apps {

// the bench's training config: Task Goal on `threads` threads, no evaluation episodes, no status lines
inline rl::TrainConfig bench_train_config(int threads) {
  rl::TrainConfig cfg;
  cfg.task = "goal";
  cfg.threads = threads;
  cfg.eval_episodes = 0;
  cfg.final_eval_episodes = 0;
  cfg.status_every = 0;
  return cfg;
}

struct TimedTraining {
  double samples = 0, seconds = 0;
  double forward_flops_per_sample = 0;  // the policy's actor and critic, from their layout
};

// `updates` updates of a fresh policy; the clock covers the training only, not building the agent
inline TimedTraining time_training(rl::TrainConfig cfg, int updates) {
  rl::validate(cfg);
  rl::Agent agent = rl::build_agent(cfg);
  rl::RunState state;
  state.adam.reset(*agent.policy);
  const auto t0 = std::chrono::steady_clock::now();
  const rl::RunCounters c = rl::train_in_memory(cfg, agent, state, updates);
  TimedTraining t;
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t.samples = c.samples;
  t.forward_flops_per_sample = agent.policy->actor.flops_per_sample() + agent.policy->critic.flops_per_sample();
  return t;
}

}  // namespace ir2l::apps
