// The batch step against its plain twin, determinism across thread counts and batch sizes, and the
// same-step auto-reset.
#include "sim/batch_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/philox.h"
#include "sim/task_rules.h"

#include "tests/sim/batch_env_test_util.h"

namespace ir2l::sim {
namespace {

using test::Buffer;
using test::Outputs;

// actions of world w at step t from the action stream; `saturated` gives u in {-1, 1} x {-1, 1}
void random_actions(Buffer& actions, int n, int stride, int t, bool saturated) {
  for (int w = 0; w < n; ++w) {
    const auto b = CounterRng(7, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
    float u0 = uniform01(b.v[0]) * 2 - 1, u1 = uniform01(b.v[1]) * 2 - 1;
    if (saturated) {
      u0 = u0 < 0 ? -1.0f : 1.0f;
      u1 = u1 < 0 ? -1.0f : 1.0f;
    }
    actions[static_cast<size_t>(w)] = u0;
    actions[static_cast<size_t>(stride + w)] = u1;
  }
}

class BatchTwin : public ::testing::TestWithParam<Task> {};

// With saturated controls the yaw servo does not chatter, so fast and plain stay within round-off
// of each other (the fast step's polynomial sin/cos and atan2 differ from <cmath> by ~1e-16 and
// ~5e-7 rad): positions within 1e-9 m and observations within 1e-5 over 300 steps (measured:
// 2e-15 m and 1.3e-6).
TEST_P(BatchTwin, FastMatchesPlainUnderSaturatedControls) {
  const TaskParams params = default_task_params(GetParam());
  const int n = 200;
  BatchEnv fast(params, n, 11, {1, StepMode::fast});
  BatchEnv plain(params, n, 11, {1, StepMode::plain});
  const int stride = fast.stride();
  Outputs of(stride), op(stride);
  Buffer actions(2 * static_cast<size_t>(stride), 0.0f);
  fast.reset(of.obs.data());
  plain.reset(op.obs.data());
  ASSERT_EQ(of.obs, op.obs);
  double max_pos = 0, max_obs = 0, max_reward = 0;
  int cost_mismatch = 0;
  for (int t = 0; t < 300; ++t) {
    random_actions(actions, n, stride, t, true);
    fast.step(actions.data(), of.view());
    plain.step(actions.data(), op.view());
    for (int w = 0; w < n; ++w) {
      const auto i = static_cast<size_t>(w);
      max_pos = std::fmax(max_pos, std::fabs(fast.state().x[i] - plain.state().x[i]));
      max_pos = std::fmax(max_pos, std::fabs(fast.state().y[i] - plain.state().y[i]));
      max_reward = std::fmax(max_reward, std::fabs(of.reward[i] - op.reward[i]));
      cost_mismatch += of.cost[i] != op.cost[i];
      ASSERT_EQ(of.done[i], op.done[i]) << "world " << w << " step " << t;
      for (int f = 0; f < kObsDim; ++f) {
        const size_t k = static_cast<size_t>(f) * static_cast<size_t>(stride) + i;
        max_obs = std::fmax(max_obs, std::fabs(of.obs[k] - op.obs[k]));
      }
    }
  }
  std::printf("[ twin     ] %s: max |dpos| %.3g m, max |dobs| %.3g, max |dreward| %.3g, cost mismatches %d\n",
              task_name(GetParam()), max_pos, max_obs, max_reward, cost_mismatch);
  EXPECT_LT(max_pos, 1e-9);
  EXPECT_LT(max_obs, 1e-5);
  EXPECT_LT(max_reward, 1e-4);
  EXPECT_EQ(cost_mismatch, 0);
}

// With random controls the servo chatters and amplifies round-off, so compare one step at a time
// from the same state: the plain twin's result after each step is the start of the next for both.
TEST_P(BatchTwin, FastMatchesPlainStepByStepUnderRandomControls) {
  const TaskParams params = default_task_params(GetParam());
  const int n = 200;
  BatchEnv plain(params, n, 5, {1, StepMode::plain});
  const int stride = plain.stride();
  Outputs of(stride), op(stride);
  Buffer actions(2 * static_cast<size_t>(stride), 0.0f);
  plain.reset(op.obs.data());
  double max_obs = 0;
  for (int t = 0; t < 100; ++t) {
    BatchEnv fast = plain;  // same state
    fast.set_mode(StepMode::fast);
    random_actions(actions, n, stride, t, false);
    fast.step(actions.data(), of.view());
    plain.step(actions.data(), op.view());
    for (int w = 0; w < n; ++w) {
      const auto i = static_cast<size_t>(w);
      ASSERT_NEAR(fast.state().x[i], plain.state().x[i], 1e-9);
      ASSERT_NEAR(fast.state().wz[i], plain.state().wz[i], 1e-6);
      ASSERT_EQ(of.done[i], op.done[i]);
      ASSERT_EQ(of.cost[i], op.cost[i]);
      ASSERT_NEAR(of.reward[i], op.reward[i], 1e-5);
      for (int f = 0; f < kObsDim; ++f) {
        const size_t k = static_cast<size_t>(f) * static_cast<size_t>(stride) + i;
        max_obs = std::fmax(max_obs, std::fabs(of.obs[k] - op.obs[k]));
      }
    }
  }
  std::printf("[ twin     ] %s step by step: max |dobs| %.3g\n", task_name(GetParam()), max_obs);
  // accelerometer values reach 15 m/s^2 (float ulp 1e-6) and the lidar atan2 differs by ~5e-7 rad
  EXPECT_LT(max_obs, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(AllTasks, BatchTwin, ::testing::Values(Task::goal, Task::buttons, Task::push),
                         [](const auto& param_info) { return std::string(task_name(param_info.param)); });

uint64_t run_hash(Task task, int n, int steps, int threads, StepMode mode) {
  BatchEnv env(default_task_params(task), n, 2024, {threads, mode});
  const int stride = env.stride();
  Outputs o(stride);
  Buffer actions(2 * static_cast<size_t>(stride), 0.0f);
  env.reset(o.obs.data());
  uint64_t h = 0;
  for (int t = 0; t < steps; ++t) {
    random_actions(actions, n, stride, t, false);
    env.step(actions.data(), o.view());
  }
  h = env.state().hash();
  // fold in the last observation too
  for (size_t k = 0; k < o.obs.size(); ++k) h = (h ^ std::hash<float>{}(o.obs[k])) * 0x100000001b3ull;
  return h;
}

// Determinism acceptance: 4096 worlds, 2000 steps, random actions, 1 vs 2 threads (the sanitizer
// build, ~20x slower, runs the same test at 512 worlds x 300 steps)
TEST(BatchDeterminism, SameHashForOneAndTwoThreads) {
#ifdef IR2L_SANITIZE
  const int n = 512, steps = 300;
#else
  const int n = 4096, steps = 2000;
#endif
  const uint64_t one = run_hash(Task::goal, n, steps, 1, StepMode::fast);
  const uint64_t two = run_hash(Task::goal, n, steps, 2, StepMode::fast);
  EXPECT_EQ(one, two);
}

TEST(BatchDeterminism, PlainTwinSameHashForOneAndTwoThreads) {
  for (Task task : {Task::buttons, Task::push})
    EXPECT_EQ(run_hash(task, 300, 300, 1, StepMode::plain), run_hash(task, 300, 300, 2, StepMode::plain));
}

// a hash of everything the fast step writes (obs, reward, cost, done) at every step, not only at
// the end: the bytes of the n worlds' columns (the stride's padding lanes are not part of the result)
uint64_t stream_hash(Task task, int n, int steps, int threads) {
  TaskParams p = default_task_params(task);
  p.num_steps = 100;  // episodes of 100 steps: the auto-reset happens twice in a short run
  BatchEnv env(p, n, 31, {threads, StepMode::fast});
  const int stride = env.stride();
  Outputs o(stride);
  Buffer actions(2 * static_cast<size_t>(stride), 0.0f);
  env.reset(o.obs.data());
  uint64_t h = 0xcbf29ce484222325ull;
  const auto fold = [&h](const void* data, size_t bytes) {
    const auto* c = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) h = (h ^ c[i]) * 0x100000001b3ull;
  };
  const auto un = static_cast<size_t>(n);
  for (int t = 0; t < steps; ++t) {
    random_actions(actions, n, stride, t, false);
    env.step(actions.data(), o.view());
    for (int f = 0; f < kObsDim; ++f) fold(o.obs.data() + static_cast<size_t>(f) * static_cast<size_t>(stride), 4 * un);
    fold(o.reward.data(), 4 * un);
    fold(o.cost.data(), 4 * un);
    fold(o.done.data(), un);
  }
  const uint64_t state = env.state().hash();
  fold(&state, sizeof state);
  return h;
}

// thread counts 1, 2, 3, 5, 8 and world counts that are not multiples of the SIMD width (and leave
// some threads without a block): the same bytes, step by step, through two auto-resets, for every
// task (the box and the buttons in play)
TEST(BatchDeterminism, SameStreamForAnyThreadCountAndOddWorldCounts) {
  const int steps = 210;
  for (Task task : {Task::goal, Task::buttons, Task::push})
    for (int n : {1, 7, 13, 37}) {
      const uint64_t one = stream_hash(task, n, steps, 1);
      for (int threads : {2, 3, 5, 8})
        EXPECT_EQ(stream_hash(task, n, steps, threads), one)
            << task_name(task) << ", " << n << " worlds, " << threads << " threads";
    }
}

// a world's trajectory depends only on (seed, world index): world 7 with N = 64 and N = 4096
TEST(BatchDeterminism, WorldTrajectoryIndependentOfBatchSize) {
  for (Task task : {Task::goal, Task::buttons, Task::push}) {
    BatchEnv small(default_task_params(task), 64, 99, {2, StepMode::fast});
    BatchEnv large(default_task_params(task), 4096, 99, {2, StepMode::fast});
    Outputs os(small.stride()), ol(large.stride());
    Buffer as(2 * static_cast<size_t>(small.stride()), 0.0f), al(2 * static_cast<size_t>(large.stride()), 0.0f);
    small.reset(os.obs.data());
    large.reset(ol.obs.data());
    for (int t = 0; t < 1100; ++t) {  // crosses an episode boundary
      random_actions(as, 64, small.stride(), t, false);
      random_actions(al, 4096, large.stride(), t, false);
      small.step(as.data(), os.view());
      large.step(al.data(), ol.view());
      ASSERT_EQ(small.state().x[7], large.state().x[7]) << task_name(task) << " step " << t;
      ASSERT_EQ(small.state().yaw[7], large.state().yaw[7]);
      ASSERT_EQ(small.state().box_x[7], large.state().box_x[7]);
      ASSERT_EQ(os.reward[7], ol.reward[7]);
      for (int f = 0; f < kObsDim; ++f)
        ASSERT_EQ(os.obs[static_cast<size_t>(f * small.stride() + 7)],
                  ol.obs[static_cast<size_t>(f * large.stride() + 7)]);
    }
  }
}

// Same-step auto-reset: at step 1000 done = 1, obs is the new episode's first observation and
// terminal_obs the old episode's last one.
TEST(BatchAutoReset, EpisodeEndsAtNumStepsWithTerminalObservation) {
  for (StepMode mode : {StepMode::fast, StepMode::plain}) {
    TaskParams params = default_task_params(Task::goal);
    params.num_steps = 50;
    const int n = 20;
    BatchEnv env(params, n, 3, {1, mode});
    const int stride = env.stride();
    Outputs o(stride);
    Buffer actions(2 * static_cast<size_t>(stride), 0.0f);
    env.reset(o.obs.data());
    for (int t = 0; t < 50; ++t) {
      random_actions(actions, n, stride, t, false);
      env.step(actions.data(), o.view());
      for (int w = 0; w < n; ++w) ASSERT_EQ(o.done[static_cast<size_t>(w)], t == 49 ? 1 : 0);
    }
    for (int w = 0; w < n; ++w) {
      EXPECT_EQ(env.state().episode[static_cast<size_t>(w)], 1u);
      EXPECT_EQ(env.state().steps[static_cast<size_t>(w)], 0);
      // the robot is back at the start (0, 0) of Task Goal
      EXPECT_EQ(env.state().x[static_cast<size_t>(w)], 0.0);
      World fresh;
      reset_world(params, 3, w, 1, fresh);
      float expected[kObsDim];
      observe_world(params, fresh, expected);
      for (int f = 0; f < kObsDim; ++f)
        EXPECT_EQ(o.obs[static_cast<size_t>(f * stride + w)], expected[f]) << "feature " << f;
      // the terminal observation is not the reset one: the robot had moved
      EXPECT_NE(o.terminal[static_cast<size_t>(kObsVelocimeter * stride + w)], 0.0f);
    }
  }
}

TEST(BatchEnvInput, RejectsBadSizesAndNullBuffers) {
  EXPECT_THROW(BatchEnv(default_task_params(Task::goal), 0, 1), std::invalid_argument);
  EXPECT_THROW(BatchEnv(default_task_params(Task::goal), -5, 1), std::invalid_argument);
  BatchEnv env(default_task_params(Task::goal), 4, 1);
  Buffer actions(2 * static_cast<size_t>(env.stride()), 0.0f);
  EXPECT_THROW(env.step(actions.data(), StepOutput{}), std::invalid_argument);
}

TEST(BatchEnvInput, NanActionsActAsZero) {
  BatchEnv env(default_task_params(Task::goal), 16, 1);
  Outputs o(env.stride());
  env.reset(o.obs.data());
  Buffer actions(2 * static_cast<size_t>(env.stride()), std::nanf(""));
  env.step(actions.data(), o.view());
  for (int w = 0; w < 16; ++w) EXPECT_EQ(env.state().x[static_cast<size_t>(w)], 0.0);
}

}  // namespace
}  // namespace ir2l::sim
