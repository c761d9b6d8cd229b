// ir2l rollout: N worlds driven by a policy; prints the throughput and episode statistics.
#include <omp.h>

#include <chrono>
#include <cstdio>

#include "apps/commands.h"
#include "common/philox.h"
#include "sim/batch_env.h"

namespace ir2l::apps {
namespace {

struct RolloutArgs {
  std::string task = "goal", preset, policy = "random", mode = "fast";
  int worlds = 16384, steps = 1000, threads = 0;
  uint64_t seed = 0;
};

void run_rollout(const RolloutArgs& args) {
  if (args.worlds <= 0) throw std::invalid_argument("--worlds must be > 0 (got " + std::to_string(args.worlds) + ")");
  if (args.steps <= 0) throw std::invalid_argument("--steps must be > 0 (got " + std::to_string(args.steps) + ")");
  if (args.threads < 0) throw std::invalid_argument("--threads must be >= 0 (got " + std::to_string(args.threads) + ")");
  if (args.policy != "random") throw std::invalid_argument("unknown --policy '" + args.policy + "' (expected random)");
  if (args.mode != "fast" && args.mode != "plain")
    throw std::invalid_argument("unknown --mode '" + args.mode + "' (expected fast or plain)");
  const sim::TaskParams params = resolve_task(args.task, args.preset);
  const int threads = args.threads > 0 ? args.threads : omp_get_max_threads();
  sim::BatchEnv env(params, args.worlds, args.seed,
                    {threads, args.mode == "fast" ? sim::StepMode::fast : sim::StepMode::plain});
  const auto stride = static_cast<size_t>(env.stride());
  AlignedVector<float> obs(sim::kObsDim * stride), actions(2 * stride, 0.0f), reward(stride), cost(stride);
  std::vector<uint8_t> done(stride);
  env.reset(obs.data());
  const sim::StepOutput out{obs.data(), reward.data(), cost.data(), done.data(), nullptr, nullptr};

  double env_seconds = 0, total_reward = 0, total_cost = 0;
  long episodes = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int t = 0; t < args.steps; ++t) {
    // uniform random actions in [-1, 1]^2 from each world's action stream
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int w = 0; w < args.worlds; ++w) {
      const auto b = CounterRng(args.seed, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
      actions[static_cast<size_t>(w)] = uniform01(b.v[0]) * 2.0f - 1.0f;
      actions[stride + static_cast<size_t>(w)] = uniform01(b.v[1]) * 2.0f - 1.0f;
    }
    const auto t0 = std::chrono::steady_clock::now();
    env.step(actions.data(), out);
    env_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (int w = 0; w < args.worlds; ++w) {
      total_reward += reward[static_cast<size_t>(w)];
      total_cost += cost[static_cast<size_t>(w)];
      episodes += done[static_cast<size_t>(w)];
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double samples = static_cast<double>(args.worlds) * args.steps;
  std::printf("task %s, %d worlds x %d steps, %d threads, %s step, policy %s\n", sim::task_name(params.task),
              args.worlds, args.steps, threads, args.mode.c_str(), args.policy.c_str());
  std::printf("env steps/s: %.3g (step() only, %.2f s)   with action sampling and bookkeeping: %.3g (%.2f s)\n",
              samples / env_seconds, env_seconds, samples / wall, wall);
  std::printf("episodes finished: %ld   mean reward per step: %.4g   hazard cost per step: %.4g\n", episodes,
              total_reward / samples, total_cost / samples);
}

}  // namespace

void add_rollout_command(CLI::App& app) {
  auto args = std::make_shared<RolloutArgs>();
  CLI::App* cmd = app.add_subcommand("rollout", "Step N worlds with a policy and report the throughput");
  cmd->add_option("--task", args->task, "Task: goal, buttons or push")->capture_default_str();
  cmd->add_option("--preset", args->preset, "Task preset file (TOML, see data/tasks); overrides --task");
  cmd->add_option("--worlds", args->worlds, "Number of worlds stepped together")->capture_default_str();
  cmd->add_option("--steps", args->steps, "Env steps per world")->capture_default_str();
  cmd->add_option("--policy", args->policy, "Policy: random (uniform in [-1, 1]^2)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "OpenMP threads (0: all cores)")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of layouts and actions")->capture_default_str();
  cmd->add_option("--mode", args->mode, "Step implementation: fast (SIMD blocks) or plain (the scalar twin)")
      ->capture_default_str();
  cmd->callback([args] { run_command("rollout", [&] { run_rollout(*args); }); });
}

}  // namespace ir2l::apps
