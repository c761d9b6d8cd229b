// Throughput of the simulators: env steps per second of BatchEnv (fast SIMD step and the plain
// scalar twin) and of the Box2D ReferenceEnv, for every task x number of worlds x thread count.
//
//   bench_sim [google-benchmark flags], e.g.
//   bench_sim --benchmark_filter='BM_(Fast|Plain|Box2D)/task:2/worlds:16384/threads:2'
//             --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
//
// items_per_second = env steps/s (one env step = one world advanced by 0.02 s, rules and the
// 92-float observation included). Random actions uniform in [-1, 1]^2 are drawn before the timed
// region from the counter RNG (stream kStreamActions) and cycled through; each iteration steps
// every world `steps` times.
//
// Episode ends are kept out of the step figures (num_steps raised to 2^30): every world starts at
// step 0, so with MODEL.md's 1000 steps all worlds would reset in the same step and whether a
// timed run contains that burst would depend on the number of worlds (small batches run more
// steps). Goal events and their re-spawns stay in. The reset cost is measured on its own
// (BM_*Reset, items = worlds reset); in training it adds reset_time / 1000 per env step.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "common/aligned.h"
#include "common/philox.h"
#include "sim/batch_env.h"
#include "sim/observation_layout.h"
#include "sim/reference/reference_env.h"
#include "sim/task_params.h"

namespace sim = ir2l::sim;

namespace {

constexpr int kActionSets = 16;  // distinct [2][stride] action arrays, cycled
constexpr uint64_t kSeed = 2024;

const sim::Task kTasks[] = {sim::Task::goal, sim::Task::buttons, sim::Task::push};

// buffers of one env: actions (pre-generated) and the outputs of step()
struct Buffers {
  int stride = 0;
  std::vector<ir2l::AlignedVector<float>> actions;
  ir2l::AlignedVector<float> obs, reward, cost;
  ir2l::AlignedVector<uint8_t> done;

  Buffers(int num_worlds, int padded) : stride(padded) {
    const auto s = static_cast<size_t>(padded);
    for (int k = 0; k < kActionSets; ++k) {
      ir2l::AlignedVector<float> a(2 * s, 0.0f);
      for (int w = 0; w < num_worlds; ++w) {
        ir2l::CounterRng rng(kSeed, static_cast<uint32_t>(w), static_cast<uint32_t>(k), ir2l::kStreamActions);
        a[static_cast<size_t>(w)] = rng.uniform(-1.0f, 1.0f);
        a[s + static_cast<size_t>(w)] = rng.uniform(-1.0f, 1.0f);
      }
      actions.push_back(std::move(a));
    }
    obs.assign(static_cast<size_t>(sim::kObsDim) * s, 0.0f);
    reward.assign(s, 0.0f);
    cost.assign(s, 0.0f);
    done.assign(s, 0);
  }
  sim::StepOutput output() { return {obs.data(), reward.data(), cost.data(), done.data(), nullptr, nullptr}; }
};

template <class Env>
void run_steps(benchmark::State& st, Env& env, Buffers& buf, int steps_per_iter, int num_worlds) {
  const sim::StepOutput out = buf.output();
  env.step(buf.actions[0].data(), out);  // warm-up (first touch of the buffers)
  int k = 1;
  for (auto _ : st) {
    for (int s = 0; s < steps_per_iter; ++s) {
      env.step(buf.actions[static_cast<size_t>(k)].data(), out);
      k = (k + 1) % kActionSets;
    }
    benchmark::DoNotOptimize(buf.obs.data());
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * static_cast<int64_t>(steps_per_iter) * num_worlds);
}

sim::TaskParams bench_params(sim::Task task) {
  sim::TaskParams p = sim::default_task_params(task);
  p.num_steps = 1 << 30;
  return p;
}

void BM_BatchEnv(benchmark::State& st, sim::StepMode mode) {
  const sim::Task task = kTasks[st.range(0)];
  const int worlds = static_cast<int>(st.range(1));
  const int threads = static_cast<int>(st.range(2));
  sim::BatchEnv env(bench_params(task), worlds, kSeed, sim::BatchEnvOptions{threads, mode});
  Buffers buf(worlds, env.stride());
  env.reset(buf.obs.data());
  st.SetLabel(sim::task_name(task));
  // about 2^20 env steps per iteration, at least one step
  const int steps = worlds >= (1 << 20) ? 1 : (1 << 20) / worlds;
  run_steps(st, env, buf, mode == sim::StepMode::fast ? steps : (steps + 3) / 4, worlds);
}

void BM_Fast(benchmark::State& st) { BM_BatchEnv(st, sim::StepMode::fast); }
void BM_Plain(benchmark::State& st) { BM_BatchEnv(st, sim::StepMode::plain); }

void BM_Box2D(benchmark::State& st) {
  const sim::Task task = kTasks[st.range(0)];
  const int worlds = static_cast<int>(st.range(1));
  const int threads = static_cast<int>(st.range(2));
  ir2l::sim::reference::ReferenceEnv env(bench_params(task), worlds, kSeed,
                                         ir2l::sim::reference::ReferenceEnvOptions{threads, {}});
  Buffers buf(worlds, env.stride());
  env.reset(buf.obs.data());
  st.SetLabel(sim::task_name(task));
  // Box2D runs ~1e5 env steps/s per core: a few steps per iteration keep the run time bounded
  const int steps = worlds >= 4096 ? 1 : 4096 / worlds;
  run_steps(st, env, buf, steps, worlds);
}

// reset of every world (layout sampling with rejection, observation; ReferenceEnv: + b2World build)
void BM_BatchEnvReset(benchmark::State& st) {
  const sim::Task task = kTasks[st.range(0)];
  const int worlds = static_cast<int>(st.range(1));
  const int threads = static_cast<int>(st.range(2));
  sim::BatchEnv env(sim::default_task_params(task), worlds, kSeed, sim::BatchEnvOptions{threads, sim::StepMode::fast});
  Buffers buf(worlds, env.stride());
  for (auto _ : st) env.reset(buf.obs.data());
  st.SetLabel(sim::task_name(task));
  st.SetItemsProcessed(st.iterations() * worlds);
}

void BM_Box2DReset(benchmark::State& st) {
  const sim::Task task = kTasks[st.range(0)];
  const int worlds = static_cast<int>(st.range(1));
  const int threads = static_cast<int>(st.range(2));
  ir2l::sim::reference::ReferenceEnv env(sim::default_task_params(task), worlds, kSeed,
                                         ir2l::sim::reference::ReferenceEnvOptions{threads, {}});
  Buffers buf(worlds, env.stride());
  for (auto _ : st) env.reset(buf.obs.data());
  st.SetLabel(sim::task_name(task));
  st.SetItemsProcessed(st.iterations() * worlds);
}

// One whole episode, the same for every kind: every world from its reset layout through steps
// 10 .. 1010 (MODEL.md §1.1's 1000-step episode, its synchronized auto-reset at step 1000 included), with
// fresh actions each step (counter RNG keyed by world and step, drawn before the timed region), so
// fast, plain and Box2D step exactly the same trajectories' worth of work per world. This is the
// figure to take ratios from; the BM_Fast/BM_Plain/BM_Box2D grids above time different windows.
constexpr int kEpisodeWarmup = 10, kEpisodeSteps = 1000;

std::vector<ir2l::AlignedVector<float>> episode_actions(int num_worlds, int stride) {
  const auto s = static_cast<size_t>(stride);
  std::vector<ir2l::AlignedVector<float>> a(kEpisodeWarmup + kEpisodeSteps, ir2l::AlignedVector<float>(2 * s, 0.0f));
  for (int t = 0; t < kEpisodeWarmup + kEpisodeSteps; ++t)
    for (int w = 0; w < num_worlds; ++w) {
      ir2l::CounterRng rng(kSeed, static_cast<uint32_t>(w), static_cast<uint32_t>(kActionSets + t),
                           ir2l::kStreamActions);
      a[static_cast<size_t>(t)][static_cast<size_t>(w)] = rng.uniform(-1.0f, 1.0f);
      a[static_cast<size_t>(t)][s + static_cast<size_t>(w)] = rng.uniform(-1.0f, 1.0f);
    }
  return a;
}

template <class Env>
void run_episode(benchmark::State& st, Env& env, int num_worlds) {
  Buffers buf(num_worlds, env.stride());
  const auto actions = episode_actions(num_worlds, env.stride());
  const sim::StepOutput out = buf.output();
  for (auto _ : st) {
    st.PauseTiming();
    env.reset(buf.obs.data());
    for (int t = 0; t < kEpisodeWarmup; ++t) env.step(actions[static_cast<size_t>(t)].data(), out);
    st.ResumeTiming();
    for (int t = kEpisodeWarmup; t < kEpisodeWarmup + kEpisodeSteps; ++t)
      env.step(actions[static_cast<size_t>(t)].data(), out);
    benchmark::DoNotOptimize(buf.obs.data());
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * static_cast<int64_t>(kEpisodeSteps) * num_worlds);
}

void BM_EpisodeBatchEnv(benchmark::State& st, sim::StepMode mode) {
  const sim::Task task = kTasks[st.range(0)];
  const int worlds = static_cast<int>(st.range(1));
  sim::BatchEnv env(sim::default_task_params(task), worlds, kSeed,
                    sim::BatchEnvOptions{static_cast<int>(st.range(2)), mode});
  st.SetLabel(sim::task_name(task));
  run_episode(st, env, worlds);
}
void BM_EpisodeFast(benchmark::State& st) { BM_EpisodeBatchEnv(st, sim::StepMode::fast); }
void BM_EpisodePlain(benchmark::State& st) { BM_EpisodeBatchEnv(st, sim::StepMode::plain); }

void BM_EpisodeBox2D(benchmark::State& st) {
  const sim::Task task = kTasks[st.range(0)];
  const int worlds = static_cast<int>(st.range(1));
  ir2l::sim::reference::ReferenceEnv env(sim::default_task_params(task), worlds, kSeed,
                                         ir2l::sim::reference::ReferenceEnvOptions{static_cast<int>(st.range(2)), {}});
  st.SetLabel(sim::task_name(task));
  run_episode(st, env, worlds);
}

// fast and plain at the benchmark's 16,384 worlds; Box2D at 1024 (each world is its own b2World, so its
// steps/s does not depend on the batch; 16,384 Box2D worlds would take ~2 min per episode)
void episode_args(benchmark::internal::Benchmark* b, int worlds) {
  b->ArgNames({"task", "worlds", "threads"});
  for (int64_t task = 0; task < 3; ++task) b->Args({task, worlds, 2});
}

void reset_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"task", "worlds", "threads"});
  for (int64_t task = 0; task < 3; ++task)
    for (int64_t threads : {1, 2}) b->Args({task, 4096, threads});
}

void batch_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"task", "worlds", "threads"});
  for (int64_t task = 0; task < 3; ++task)
    for (int64_t worlds : {256, 1024, 4096, 16384, 65536})
      for (int64_t threads : {1, 2}) b->Args({task, worlds, threads});
}

void box2d_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"task", "worlds", "threads"});
  for (int64_t task = 0; task < 3; ++task)
    for (int64_t worlds : {256, 1024, 4096, 16384})
      for (int64_t threads : {1, 2}) b->Args({task, worlds, threads});
}

}  // namespace

BENCHMARK(BM_Fast)->Apply(batch_args)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Plain)->Apply(batch_args)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Box2D)->Apply(box2d_args)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);

BENCHMARK(BM_EpisodeFast)->Apply([](auto* b) {
                           episode_args(b, 16384);
                         }) -> UseRealTime() -> Iterations(1) -> Repetitions(3) -> Unit(benchmark::kMillisecond);
BENCHMARK(BM_EpisodePlain)->Apply([](auto* b) {
                            episode_args(b, 16384);
                          }) -> UseRealTime() -> Iterations(1) -> Repetitions(3) -> Unit(benchmark::kMillisecond);
BENCHMARK(BM_EpisodeBox2D)->Apply([](auto* b) {
                            episode_args(b, 1024);
                          }) -> UseRealTime() -> Iterations(1) -> Repetitions(3) -> Unit(benchmark::kMillisecond);

BENCHMARK(BM_BatchEnvReset)->Apply(reset_args)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Box2DReset)->Apply(reset_args)->UseRealTime()->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
