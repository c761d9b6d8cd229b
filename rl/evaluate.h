// Deterministic evaluation (MODEL.md §8.5): E episodes played by E worlds at once on fresh layouts
// keyed by (seed, purpose, index); policy mean, instinct mean with the *current* policy action as
// input (the authors' EvalActorCritic; `eval_instinct_input = "lagged"`: the previous step's, as in
// training), observations normalized with the frozen training statistics. Reported per episode: the
// raw task reward Σ r (no hazard term), Σ h, and the goal events (Goal: the goal reached; Buttons:
// the correct button pressed; Push: the box at the goal; sim::StepOutput::goal_met).
#pragma once

#include <cstdint>
#include <vector>

#include "rl/agent.h"
#include "rl/train_config.h"
#include "sim/task_params.h"

namespace ir2l::rl {

struct EvalResult {
  std::vector<double> returns, costs, lengths, modulation;  // per episode (modulation: mean m)
  std::vector<double> goals;                                // per episode: goal events
  double mean_return() const;
  double mean_cost() const;
  double mean_goals() const;
  double goal_fraction() const;  // of the episodes with at least one goal event
};

EvalResult evaluate(const TrainConfig& cfg, const sim::TaskParams& task, const Agent& agent, int episodes,
                    std::uint64_t seed);

// quantile q in [0, 1] with linear interpolation (numpy's default)
double quantile(std::vector<double> v, double q);

}  // namespace ir2l::rl
