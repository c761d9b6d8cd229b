#include "apps/rollout_loop.h"

#include <chrono>
#include <memory>
#include <stdexcept>
#include <vector>

#include "common/aligned.h"
#include "common/philox.h"
#include "rl/agent_actor.h"
#include "rl/checkpoint.h"
#include "sim/batch_env.h"

namespace ir2l::apps {

LoadedAgent load_agent(const std::string& checkpoint, int threads) {
  LoadedAgent a;
  rl::load_checkpoint(checkpoint, a.agent, a.state);
  rl::apply_toml(a.cfg, a.state.config_text, checkpoint + " (stored config)");
  a.cfg.threads = threads;
  if (!a.agent.policy) throw std::invalid_argument(checkpoint + ": holds no policy network");
  return a;
}

RolloutLoopStats run_rollout_loop(const RolloutLoopOptions& o, const sim::TaskParams& params, const LoadedAgent* agent,
                                  const RolloutRecording& rec) {
  if (rec.writer && rec.recorded) throw std::invalid_argument("run_rollout_loop: a writer or a recording, not both");
  const bool recording = rec.active();
  sim::BatchEnv env(params, o.worlds, o.seed, {o.threads, o.plain ? sim::StepMode::plain : sim::StepMode::fast});
  const auto stride = static_cast<size_t>(env.stride());
  AlignedVector<float> obs(sim::kObsDim * stride), actions(2 * stride, 0.0f), reward(stride), cost(stride);
  AlignedVector<float> terminal_obs(recording ? sim::kObsDim * stride : 0);
  std::vector<uint8_t> done(stride);
  std::vector<int> completed(o.episodes > 0 ? static_cast<size_t>(o.worlds) : 0, 0);
  // the agent's actions (policy, instinct, modulation) when a checkpoint acts
  AlignedVector<float> policy_actions(agent ? 2 * stride : 0), instinct_actions(agent ? 2 * stride : 0),
      modulation(agent ? stride : 0, 1.0f);
  std::unique_ptr<rl::AgentActor> actor;
  if (agent) actor = std::make_unique<rl::AgentActor>(agent->agent, agent->cfg, o.worlds);
  const rl::AgentActions acts{actions.data(), policy_actions.data(), instinct_actions.data(), modulation.data(),
                              static_cast<int>(stride)};
  int worlds_left = o.worlds;
  env.reset(obs.data());
  const sim::StepOutput out{
      obs.data(), reward.data(), cost.data(), done.data(), recording ? terminal_obs.data() : nullptr, nullptr};

  RolloutLoopStats s;
  const auto start = std::chrono::steady_clock::now();
  if (rec.writer) rec.writer->begin(obs.data(), env.state());
  if (rec.recorded) rec.recorded->begin(obs.data(), env.state());
  for (int t = 0; o.episodes > 0 ? worlds_left > 0 : t < o.steps; ++t) {
    if (actor) {
      const kernels::NoiseKey key{o.seed, static_cast<uint32_t>(t), kStreamPolicy, 0};
      actor->act(obs.data(), static_cast<int>(stride), o.sample ? &key : nullptr, acts);
    } else {
      // uniform random actions in [-1, 1]^2 from each world's action stream
#pragma omp parallel for schedule(static) num_threads(o.threads)
      for (int w = 0; w < o.worlds; ++w) {
        const auto b = CounterRng(o.seed, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
        actions[static_cast<size_t>(w)] = uniform01(b.v[0]) * 2.0f - 1.0f;
        actions[stride + static_cast<size_t>(w)] = uniform01(b.v[1]) * 2.0f - 1.0f;
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    env.step(actions.data(), out);
    s.env_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // the recorded action is the one handed to the env (the env clips it to [-1, 1])
    if (recording) {
      io::StepRecord step = io::step_record(out, actions.data(), env.state());
      if (actor) {
        step.policy_actions = policy_actions.data();
        step.instinct_actions = instinct_actions.data();
        step.modulation = modulation.data();
      }
      if (rec.writer)
        rec.writer->record(step);
      else
        rec.recorded->record(step, env.state());
    }
    for (int w = 0; w < o.worlds; ++w) {
      const auto i = static_cast<size_t>(w);
      s.total_reward += reward[i];
      s.total_cost += cost[i];
      s.episodes += done[i];
      if (o.episodes > 0 && done[i] && ++completed[i] == o.episodes) --worlds_left;
    }
    ++s.batch_steps;
  }
  if (rec.writer) rec.writer->finish();
  if (rec.recorded) rec.recorded->finish();
  s.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  s.samples = static_cast<double>(o.worlds) * s.batch_steps;
  return s;
}

}  // namespace ir2l::apps
