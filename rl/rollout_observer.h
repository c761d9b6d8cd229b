// An observer of the env steps of a rollout or an evaluation (recording them to a file is the
// use): collect_rollout and evaluate call it in the stepping thread, outside any parallel region,
// and only read what it is given, so an observed run computes exactly what an unobserved one does.
#pragma once

#include "sim/batch_env.h"

namespace ir2l::rl {

// one env step as the agent and the env left it. The env arrays of `out` have the env's stride
// ([feature][stride]); the agent's arrays hold N = env.num_worlds() worlds ([dim][N]).
struct RolloutStepView {
  int step = 0;                           // batch step (0-based)
  const sim::BatchEnv* env = nullptr;     // state after the step (auto-reset worlds: the new episode)
  const sim::StepOutput* out = nullptr;   // obs after the step, reward, cost, done, terminal_obs
  const float* final_actions = nullptr;   // [2][stride] sent to the env (the env clips to [-1, 1])
  const float* policy_actions = nullptr;  // [2][N] the policy's action (sampled, or its mean)
  const float* instinct_out = nullptr;    // [3][N] (a_I,0, a_I,1, m_raw); null without an instinct
  const float* modulation = nullptr;      // [N] m as mixed; null without an instinct
};

class RolloutObserver {
 public:
  virtual ~RolloutObserver() = default;
  // after the reset, before the first step: obs [92][stride] and the env's state
  virtual void begin(const sim::BatchEnv& env, const float* obs) = 0;
  virtual void step(const RolloutStepView& view) = 0;
  // after the last step of the rollout or evaluation
  virtual void end() = 0;
};

}  // namespace ir2l::rl
