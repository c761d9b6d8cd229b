#include "rl/evaluate.h"

#include <algorithm>
#include <cstring>
#include <numeric>

#include "rl/agent_actor.h"
#include "sim/batch_env.h"

namespace ir2l::rl {

double EvalResult::mean_return() const {
  return returns.empty() ? 0.0
                         : std::accumulate(returns.begin(), returns.end(), 0.0) / static_cast<double>(returns.size());
}
double EvalResult::mean_cost() const {
  return costs.empty() ? 0.0 : std::accumulate(costs.begin(), costs.end(), 0.0) / static_cast<double>(costs.size());
}
double EvalResult::mean_goals() const {
  return goals.empty() ? 0.0 : std::accumulate(goals.begin(), goals.end(), 0.0) / static_cast<double>(goals.size());
}
double EvalResult::goal_fraction() const {
  if (goals.empty()) return 0.0;
  const auto hit = std::count_if(goals.begin(), goals.end(), [](double g) { return g > 0; });
  return static_cast<double>(hit) / static_cast<double>(goals.size());
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

EvalResult evaluate(const TrainConfig& cfg, const sim::TaskParams& task, const Agent& agent, int episodes,
                    std::uint64_t seed) {
  EvalResult res;
  if (episodes <= 0) return res;
  const int N = episodes;
  const auto uN = static_cast<std::size_t>(N);
  // a few episodes step in this thread (kSerialWorlds)
  sim::BatchEnv env(task, N, seed,
                    {batch_threads(N, cfg.threads), cfg.plain() ? sim::StepMode::plain : sim::StepMode::fast});
  const auto stride = static_cast<std::size_t>(env.stride());
  AlignedVector<float> raw(sim::kObsDim * stride), a_final(2 * stride), reward(stride), cost(stride);
  std::vector<std::uint8_t> done(stride, 0), goal_met(stride, 0), finished(uN, 0);
  AlignedVector<float> m(uN, 1.0f);
  AgentActor actor(agent, cfg, N);
  const AgentActions acts{a_final.data(), nullptr, nullptr, m.data(), static_cast<int>(stride)};
  const sim::StepOutput out{raw.data(), reward.data(), cost.data(), done.data(), nullptr, goal_met.data()};
  res.returns.assign(uN, 0.0);
  res.costs.assign(uN, 0.0);
  res.lengths.assign(uN, 0.0);
  res.modulation.assign(uN, 0.0);
  res.goals.assign(uN, 0.0);
  env.reset(raw.data());
  int left = N;
  while (left > 0) {
    actor.act(raw.data(), static_cast<int>(stride), nullptr, acts);
    env.step(a_final.data(), out);
    for (std::size_t w = 0; w < uN; ++w) {
      if (finished[w]) continue;
      res.returns[w] += reward[w];
      res.costs[w] += cost[w];
      res.lengths[w] += 1;
      res.modulation[w] += m[w];
      res.goals[w] += goal_met[w];
      if (done[w]) {
        finished[w] = 1;
        --left;
      }
    }
  }
  for (std::size_t w = 0; w < uN; ++w) res.modulation[w] /= std::max(1.0, res.lengths[w]);
  return res;
}

}  // namespace ir2l::rl
