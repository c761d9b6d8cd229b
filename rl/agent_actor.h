// The executed actions of a trained agent for a batch of raw observations, by the evaluation rule of
// MODEL.md §8.5 (the authors' EvalActorCritic): the observation normalized with the frozen training
// statistics, the policy mean a_P (or, with `sample`, a draw from its Gaussian), the instinct mean
// o = (a_I, m_raw) on s ⊕ a_P (the current action), a_F = m·a_P + (1 − m)·a_I (composition.h).
// With `eval_instinct_input = "lagged"` the instinct sees instead the a_P of the previous act() call
// (0 at the first call, never reset at an episode's end), as the training rollout composes with
// `instinct.lagged_action` (rl/rollout.cc). Without an instinct a_F = a_P, a_I = 0, m = 1. Used by
// rl::evaluate and `ir2l rollout --checkpoint`.
#pragma once

#include <cstdint>

#include "common/aligned.h"
#include "kernels/gaussian_head.h"
#include "rl/agent.h"
#include "rl/train_config.h"

namespace ir2l::rl {

// Up to this many worlds a batch steps and infers in the calling thread (training rollouts,
// evaluation, recorded rollouts): a fork/join per step of a few worlds costs more than it saves on
// a shared 2-core machine (docs/RESULTS.md, "Paper scale"); results do not depend on it.
inline constexpr int kSerialWorlds = 64;
inline int batch_threads(int worlds, int threads) { return worlds > kSerialWorlds ? threads : 1; }

// rows 0..91 of X (leading dimension ldx) = the observation of N worlds (raw[f * ld_raw + w]),
// normalized with `rms` and clipped when norm.obs, else copied
void write_observation(const NormalizeConfig& norm, const RunningMeanStd& rms, const float* raw, int ld_raw, int N,
                       float* X, std::size_t ldx);

struct AgentActions {
  float* final_actions = nullptr;     // [2][ld]
  float* policy_actions = nullptr;    // [2][ld]
  float* instinct_actions = nullptr;  // [2][ld]
  float* modulation = nullptr;        // [ld]
  int ld = 0;
};

class AgentActor {
 public:
  // N: the batch (worlds); the agent must hold a policy and outlive the actor
  AgentActor(const Agent& agent, const TrainConfig& cfg, int N);
  // raw: [92][ld_raw] observations as the env wrote them. noise: null for the policy mean, else the
  // key of the policy's Gaussian draw (kernels::gaussian_sample, sample index = world).
  void act(const float* raw, int ld_raw, const kernels::NoiseKey* noise, const AgentActions& out);
  bool has_instinct() const { return agent_.instinct.has_value(); }

 private:
  const Agent& agent_;
  NormalizeConfig normalize_;
  bool clip_modulation_;
  bool plain_;
  bool lagged_;  // eval_instinct_input = "lagged"
  int N_;
  AlignedVector<float> X_, mean_p_, a_p_, o_, a_f_, m_;
  AlignedVector<float> a_prev_;  // lagged: the previous call's a_P [2][N], 0 before the first
};

}  // namespace ir2l::rl
