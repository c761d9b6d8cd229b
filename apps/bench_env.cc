#include "apps/bench_env.h"

#include <algorithm>
#include <chrono>
#include <cstdint>

#include "common/philox.h"
#include "sim/batch_env.h"
#include "sim/world_fields.h"

namespace ir2l::apps {
namespace {

// env steps/s of one task, fast or plain: the median over repeats of steps [10, 10 + env_steps) of
// an episode; every repeat starts from the same fresh reset and the same actions, so each repeat,
// fast or plain, steps exactly the same worlds through the same window (the work grows as the
// robots reach boxes and buttons later in an episode, so different windows would not compare)
double env_rate(const sim::TaskParams& params, const EnvBenchArgs& a, sim::StepMode mode, int repeats) {
  constexpr int kWarmup = 10;
  sim::BatchEnv env(params, a.worlds, 1, {a.threads, mode});
  const auto stride = static_cast<size_t>(env.stride());
  AlignedVector<float> obs(sim::kObsDim * stride), reward(stride), cost(stride);
  std::vector<uint8_t> done(stride);
  const int total = kWarmup + a.env_steps;
  std::vector<AlignedVector<float>> actions(static_cast<size_t>(total), AlignedVector<float>(2 * stride, 0.0f));
  for (int t = 0; t < total; ++t)
    for (int w = 0; w < a.worlds; ++w) {
      const auto b = CounterRng(1, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
      actions[static_cast<size_t>(t)][static_cast<size_t>(w)] = uniform01(b.v[0]) * 2 - 1;
      actions[static_cast<size_t>(t)][stride + static_cast<size_t>(w)] = uniform01(b.v[1]) * 2 - 1;
    }
  const sim::StepOutput out{obs.data(), reward.data(), cost.data(), done.data(), nullptr, nullptr};
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) {
    env.reset(obs.data());  // episode 0 of every world again: the same layouts
    for (int t = 0; t < kWarmup; ++t) env.step(actions[static_cast<size_t>(t)].data(), out);
    const auto t0 = std::chrono::steady_clock::now();
    for (int t = kWarmup; t < total; ++t) env.step(actions[static_cast<size_t>(t)].data(), out);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rates.push_back(static_cast<double>(a.worlds) * a.env_steps / dt);
  }
  return median_of(std::move(rates));
}

// elements per world of a WorldState field that every env step streams: one of a per-step field, one
// per object of the task of a button / hazard field, none of an event field (read only by the rare
// per-world events: episode start, goal re-spawn)
double streamed_per_world(sim::FieldKind kind, const sim::TaskParams& p) {
  switch (kind) {
    case sim::FieldKind::step:
      return 1;
    case sim::FieldKind::event:
      return 0;
    case sim::FieldKind::button:
      return p.buttons_num;
    case sim::FieldKind::hazard:
      return p.hazards_num;
  }
  return 0;
}

// bytes an env step moves per world, from the world state's field table (sim/world_fields.h) and the
// types of StepOutput: the streamed state read and written (every streamed field counted both ways:
// the table does not say which ones a step only reads), the 2 float actions read, the observation,
// reward, cost and done written. The former hand-written sum (6 doubles, 13 floats, 5 integers,
// 2 floats per object; 4 bytes each for reward, cost, done) counted 19 bytes more per step for
// every task (goal 1076 -> 1057, buttons 820 -> 801, push 964 -> 945): the two event fields
// (episode, rng_draws: 2 x 4 bytes read and written) and done as 4 bytes (it is a uint8_t).
template <class T>
constexpr double bytes_of(T* sim::StepOutput::*) {
  return sizeof(T);  // one element of an output array
}

double env_bytes_per_step(const sim::TaskParams& p) {
  double state = 0;
#define IR2L_BENCH_FIELD_BYTES(T, name, kind, member) \
  state += static_cast<double>(sizeof(T)) * streamed_per_world(sim::FieldKind::kind, p);
  IR2L_WORLD_FIELDS(IR2L_BENCH_FIELD_BYTES)
#undef IR2L_BENCH_FIELD_BYTES
  const double outputs = sim::kObsDim * bytes_of(&sim::StepOutput::obs) + bytes_of(&sim::StepOutput::reward) +
                         bytes_of(&sim::StepOutput::cost) + bytes_of(&sim::StepOutput::done);
  return 2 * state + 2 * sizeof(float) + outputs;  // 2 actions of float (BatchEnv::step)
}

}  // namespace

void add_env_figures(const EnvBenchArgs& a, const std::vector<std::pair<std::string, sim::Task>>& tasks,
                     BenchReport& report) {
  report.meta["env_steps_per_s"] = nlohmann::json::object();  // present with no task too
  for (const auto& [name, task] : tasks) {
    const sim::TaskParams params = sim::default_task_params(task);
    bench_progress("env steps/s, task " + name + ", fast");
    const double fast = env_rate(params, a, sim::StepMode::fast, a.repeats);
    bench_progress("env steps/s, task " + name + ", plain twin");
    const double plain = env_rate(params, a, sim::StepMode::plain, std::max(1, a.repeats / 2));
    const double bytes = env_bytes_per_step(params);
    Figure e =
        make_figure(FigureGroup::env, "env_steps_per_s_" + name, {"env_steps_per_s", name}, fast, plain,
                    fast * bytes / (a.bandwidth_gbytes_per_s * 1e9), "memory_bandwidth", "fraction_of_memory_bandwidth",
                    "env steps/s, " + name + " (" + std::to_string(a.worlds) + " worlds)");
    e.extra = {{"bytes_per_step", bytes}};
    report.add(std::move(e));
  }
}

}  // namespace ir2l::apps
