// One update's rollout (MODEL.md §5, §6, §7): N worlds × T steps of the current agent on a fresh batch
// of episodes (the env is rebuilt from (seed, update), so a run can resume at any update; with
// T a multiple of the episode length this is exactly the authors' episode-aligned rollout).
// Per step: observation statistics updated, observation normalized; policy acts (sampled, or its
// mean); with an instinct, x_I = s ⊕ a_P (lagged or current), o ~ instinct, a_F = m·a_P + (1−m)·a_I;
// env step; reward normalized by the return statistics; the trained net's reward (r* or r_I) stored.
// Storage is sample-major in columns (column t·N + w), features in rows: the layout towers read.
#pragma once

#include <vector>

#include "common/aligned.h"
#include "rl/agent.h"
#include "rl/rollout_observer.h"
#include "rl/train_config.h"
#include "sim/task_params.h"

namespace ir2l::rl {

struct RolloutBuffer {
  int T = 0, N = 0, D = 0, A = 0;     // steps, worlds, input dim and action dim of the trained net
  AlignedVector<float> inputs;        // [D][(T+1)·N]: column t·N + w; block T = bootstrap input
  AlignedVector<float> actions;       // [A][T·N]: the trained net's own sample (a_P, or raw o for the instinct)
  AlignedVector<float> logp;          // [T·N]
  AlignedVector<float> values;        // [(T+1)·N]
  AlignedVector<float> rewards;       // [T·N]
  AlignedVector<float> masks;         // [(T+1)·N]: masks[(t+1)·N + w] = 0 if world w was done after step t
  AlignedVector<float> returns, adv;  // [T·N]
  // PPO-Lagrangian only (empty otherwise): the cost c = h per step, V_c, its returns and advantages
  AlignedVector<float> costs, cost_returns, cost_adv;  // [T·N]
  AlignedVector<float> cost_values;                    // [(T+1)·N]

  void resize(int T, int N, int D, int A, bool with_cost = false);
  bool has_cost() const { return !costs.empty(); }
  std::size_t samples() const { return static_cast<std::size_t>(T) * static_cast<std::size_t>(N); }
  std::size_t ld() const { return static_cast<std::size_t>(T + 1) * static_cast<std::size_t>(N); }
};

struct RolloutStats {
  double collisions = 0;      // Σ h over all samples
  double goals = 0;           // goal events over all samples (goal reached, button pressed, box in goal)
  double raw_reward = 0;      // Σ r over all samples
  double train_reward = 0;    // Σ of the trained net's reward
  double modulation = 0;      // Σ m (IR²L runs)
  int episodes = 0;           // episodes finished in this rollout
  double episode_return = 0;  // Σ over finished episodes of their raw return
  double episode_cost = 0;    // Σ over finished episodes of their Σ h
  double episode_length = 0;
};

// the trained network of a config (the policy, or the instinct in Phase 2)
inline ActorCritic& trained_net(Agent& a, const TrainConfig& c) {
  return c.trains_instinct() ? *a.instinct : *a.policy;
}

// a PPO-Lagrangian agent (agent.cost_critic) also fills the cost buffers: c = h, V_c(s_t) for t = 0..T.
// observer (optional): sees every env step (recording); the results do not depend on it
RolloutStats collect_rollout(const TrainConfig& cfg, const sim::TaskParams& task, Agent& agent, int update,
                             RolloutBuffer& buf, RolloutObserver* observer = nullptr);

}  // namespace ir2l::rl
