// The GPU simulator (sim/cuda) against the CPU plain step: same seed, same actions, all three tasks.
// Tolerances (docs/CUDA.md): the GPU runs the plain twin's own source without FMA contraction; what
// differs is CUDA's libm (double sin/cos within 2 ulp, float atan2 within 3 ulp) against glibc and
// g++'s FMA contraction under -march=native. Integer state (episode, layout draws, correct button,
// timers, step counts, done, cost) must match exactly.
#include "sim/cuda/cuda_batch_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "common/philox.h"
#include "gpu_test_util.h"
#include "kernels/cuda/device_buffer.h"
#include "sim/batch_env.h"

namespace ir2l::sim::cuda {
namespace {

using kernels::cuda::DeviceBuffer;

// the step's output arrays, on the host (std::vector) or on the device (DeviceBuffer)
template <template <class> class Buf>
struct Outputs {
  explicit Outputs(int stride)
      : obs(static_cast<size_t>(kObsDim) * static_cast<size_t>(stride)),
        terminal(obs.size()),
        reward(static_cast<size_t>(stride)),
        cost(reward.size()),
        done(reward.size()),
        goal(reward.size()) {}
  StepOutput view() { return {obs.data(), reward.data(), cost.data(), done.data(), terminal.data(), goal.data()}; }
  Buf<float> obs, terminal, reward, cost;
  Buf<uint8_t> done, goal;
};
template <class T>
using HostVector = std::vector<T>;
using HostOut = Outputs<HostVector>;
using DevOut = Outputs<DeviceBuffer>;

// the actions of world w at step t (tests/sim/batch_env_test.cc's stream); saturated: u in {-1, 1}^2
std::vector<float> actions_at(int n, int stride, int t, bool saturated) {
  std::vector<float> a(2 * static_cast<size_t>(stride), 0.0f);
  for (int w = 0; w < n; ++w) {
    const auto b = CounterRng(7, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
    float u0 = uniform01(b.v[0]) * 2 - 1, u1 = uniform01(b.v[1]) * 2 - 1;
    if (saturated) {
      u0 = u0 < 0 ? -1.0f : 1.0f;
      u1 = u1 < 0 ? -1.0f : 1.0f;
    }
    a[static_cast<size_t>(w)] = u0;
    a[static_cast<size_t>(stride + w)] = u1;
  }
  return a;
}

// integer fields identical, float fields within tol (positions and velocities of robot and box)
void expect_same_state(const WorldState& gpu, const WorldState& cpu, double pos_tol, const char* where) {
  for (int w = 0; w < cpu.num_worlds; ++w) {
    const auto i = static_cast<size_t>(w);
    ASSERT_EQ(gpu.episode[i], cpu.episode[i]) << where << " world " << w;
    ASSERT_EQ(gpu.rng_draws[i], cpu.rng_draws[i]) << where << " world " << w;
    ASSERT_EQ(gpu.goal_button[i], cpu.goal_button[i]) << where << " world " << w;
    ASSERT_EQ(gpu.buttons_timer[i], cpu.buttons_timer[i]) << where << " world " << w;
    ASSERT_EQ(gpu.steps[i], cpu.steps[i]) << where << " world " << w;
    ASSERT_NEAR(gpu.x[i], cpu.x[i], pos_tol) << where << " world " << w;
    ASSERT_NEAR(gpu.y[i], cpu.y[i], pos_tol) << where << " world " << w;
    ASSERT_NEAR(gpu.box_x[i], cpu.box_x[i], pos_tol) << where << " world " << w;
    ASSERT_NEAR(gpu.box_y[i], cpu.box_y[i], pos_tol) << where << " world " << w;
    ASSERT_NEAR(gpu.goal_x[i], cpu.goal_x[i], pos_tol) << where << " world " << w;
    ASSERT_NEAR(gpu.goal_y[i], cpu.goal_y[i], pos_tol) << where << " world " << w;
  }
}

double max_obs_diff(const std::vector<float>& a, const std::vector<float>& b, int n, int stride) {
  double m = 0;
  for (int f = 0; f < kObsDim; ++f)
    for (int w = 0; w < n; ++w) {
      const size_t k = static_cast<size_t>(f) * static_cast<size_t>(stride) + static_cast<size_t>(w);
      m = std::fmax(m, std::fabs(static_cast<double>(a[k]) - b[k]));
    }
  return m;
}

class CudaSimParity : public ::testing::TestWithParam<Task> {};

// reset: the same layouts from the same seed (the layout stream is integer Philox; positions are
// lo + (hi − lo)·u in float on both sides)
TEST_P(CudaSimParity, ResetGivesTheCpuLayouts) {
  IR2L_REQUIRE_GPU();
  const TaskParams params = default_task_params(GetParam());
  const int n = 1000;
  BatchEnv cpu(params, n, 17, {1, StepMode::plain});
  CudaBatchEnv gpu(params, n, 17);
  const int stride = cpu.stride();
  ASSERT_EQ(gpu.stride(), stride);
  HostOut ho(stride);
  DevOut dout(stride);
  cpu.reset(ho.obs.data());
  gpu.reset(dout.obs.data());
  WorldState gs;
  gpu.download(gs);
  expect_same_state(gs, cpu.state(), 1e-6, "reset");
  const double d = max_obs_diff(dout.obs.to_host(), ho.obs, n, stride);
  std::printf("[ gpu twin ] %s reset: max |dobs| %.3g\n", task_name(GetParam()), d);
  EXPECT_LT(d, 1e-5);
}

// Saturated controls: the servo does not chatter, so the two trajectories stay within round-off
// over 300 steps (goal events and the 1000-step episode end included in the integer checks).
TEST_P(CudaSimParity, SaturatedTrajectoryMatchesCpu) {
  IR2L_REQUIRE_GPU();
  const TaskParams params = default_task_params(GetParam());
  const int n = 500;
  BatchEnv cpu(params, n, 11, {1, StepMode::plain});
  CudaBatchEnv gpu(params, n, 11);
  const int stride = cpu.stride();
  HostOut ho(stride);
  DevOut dout(stride);
  DeviceBuffer<float> dact;
  cpu.reset(ho.obs.data());
  gpu.reset(dout.obs.data());
  double max_obs = 0, max_reward = 0;
  WorldState gs;
  for (int t = 0; t < 300; ++t) {
    const std::vector<float> a = actions_at(n, stride, t, true);
    dact.upload(a);
    cpu.step(a.data(), ho.view());
    gpu.step(dact.data(), dout.view());
    gpu.download(gs);
    ASSERT_NO_FATAL_FAILURE(expect_same_state(gs, cpu.state(), 1e-5, "saturated"));
    const auto done = dout.done.to_host();
    const auto cost = dout.cost.to_host();
    const auto reward = dout.reward.to_host();
    for (int w = 0; w < n; ++w) {
      const auto i = static_cast<size_t>(w);
      ASSERT_EQ(done[i], ho.done[i]) << "world " << w << " step " << t;
      ASSERT_EQ(cost[i], ho.cost[i]) << "world " << w << " step " << t;
      max_reward = std::fmax(max_reward, std::fabs(static_cast<double>(reward[i]) - ho.reward[i]));
    }
    max_obs = std::fmax(max_obs, max_obs_diff(dout.obs.to_host(), ho.obs, n, stride));
  }
  std::printf("[ gpu twin ] %s saturated: max |dobs| %.3g, max |dreward| %.3g\n", task_name(GetParam()), max_obs,
              max_reward);
  EXPECT_LT(max_obs, 1e-4);
  EXPECT_LT(max_reward, 1e-4);
}

// Random controls: the unsaturated servo amplifies round-off (~4.9x per substep), so compare one
// step at a time from the same state: the CPU state after each step is uploaded as the next start.
TEST_P(CudaSimParity, StepByStepUnderRandomControlsMatchesCpu) {
  IR2L_REQUIRE_GPU();
  const TaskParams params = default_task_params(GetParam());
  const int n = 500;
  BatchEnv cpu(params, n, 5, {1, StepMode::plain});
  CudaBatchEnv gpu(params, n, 5);
  const int stride = cpu.stride();
  HostOut ho(stride);
  DevOut dout(stride);
  DeviceBuffer<float> dact;
  cpu.reset(ho.obs.data());
  gpu.reset(dout.obs.data());
  double max_obs = 0, max_terminal = 0;
  WorldState gs;
  for (int t = 0; t < 150; ++t) {
    gpu.upload(cpu.state());
    const std::vector<float> a = actions_at(n, stride, t, false);
    dact.upload(a);
    cpu.step(a.data(), ho.view());
    gpu.step(dact.data(), dout.view());
    gpu.download(gs);
    ASSERT_NO_FATAL_FAILURE(expect_same_state(gs, cpu.state(), 1e-8, "step by step"));
    const auto done = dout.done.to_host();
    const auto cost = dout.cost.to_host();
    const auto reward = dout.reward.to_host();
    const auto goal = dout.goal.to_host();
    for (int w = 0; w < n; ++w) {
      const auto i = static_cast<size_t>(w);
      ASSERT_NEAR(gs.wz[i], cpu.state().wz[i], 1e-5) << "world " << w << " step " << t;
      ASSERT_EQ(done[i], ho.done[i]) << "world " << w << " step " << t;
      ASSERT_EQ(cost[i], ho.cost[i]) << "world " << w << " step " << t;
      ASSERT_EQ(goal[i], ho.goal[i]) << "world " << w << " step " << t;
      ASSERT_NEAR(reward[i], ho.reward[i], 1e-5) << "world " << w << " step " << t;
    }
    max_obs = std::fmax(max_obs, max_obs_diff(dout.obs.to_host(), ho.obs, n, stride));
    const auto term = dout.terminal.to_host();
    for (int w = 0; w < n; ++w)
      if (ho.done[static_cast<size_t>(w)])
        for (int f = 0; f < kObsDim; ++f) {
          const size_t k = static_cast<size_t>(f) * static_cast<size_t>(stride) + static_cast<size_t>(w);
          max_terminal = std::fmax(max_terminal, std::fabs(static_cast<double>(term[k]) - ho.terminal[k]));
        }
  }
  std::printf("[ gpu twin ] %s step by step: max |dobs| %.3g, max |dterminal| %.3g\n", task_name(GetParam()), max_obs,
              max_terminal);
  // the accelerometer reaches 15 m/s^2 and carries the float contact impulses / 2 ms
  EXPECT_LT(max_obs, 1e-4);
  EXPECT_LT(max_terminal, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(AllTasks, CudaSimParity, ::testing::Values(Task::goal, Task::buttons, Task::push),
                         [](const auto& param_info) { return std::string(task_name(param_info.param)); });

// the episode end at num_steps: done, terminal observation and the new episode's layout as on the CPU
TEST(CudaSimAutoReset, EpisodeEndMatchesCpu) {
  IR2L_REQUIRE_GPU();
  TaskParams params = default_task_params(Task::goal);
  params.num_steps = 30;
  const int n = 64;
  BatchEnv cpu(params, n, 3, {1, StepMode::plain});
  CudaBatchEnv gpu(params, n, 3);
  const int stride = cpu.stride();
  HostOut ho(stride);
  DevOut dout(stride);
  DeviceBuffer<float> dact;
  cpu.reset(ho.obs.data());
  gpu.reset(dout.obs.data());
  WorldState gs;
  for (int t = 0; t < 30; ++t) {
    gpu.upload(cpu.state());
    const std::vector<float> a = actions_at(n, stride, t, false);
    dact.upload(a);
    cpu.step(a.data(), ho.view());
    gpu.step(dact.data(), dout.view());
  }
  gpu.download(gs);
  const auto done = dout.done.to_host();
  for (int w = 0; w < n; ++w) {
    ASSERT_EQ(done[static_cast<size_t>(w)], 1) << "world " << w;
    ASSERT_EQ(gs.episode[static_cast<size_t>(w)], 1u) << "world " << w;
  }
  expect_same_state(gs, cpu.state(), 1e-6, "after the auto-reset");
  EXPECT_LT(max_obs_diff(dout.obs.to_host(), ho.obs, n, stride), 1e-5);
}

// a failed layout is reported, not silently used (the CPU throws LayoutError)
TEST(CudaSimLayout, ImpossibleLayoutThrows) {
  IR2L_REQUIRE_GPU();
  TaskParams params = default_task_params(Task::goal);
  params.hazards_num = 30;
  params.hazards.keepout_m = 0.6f;  // 30 discs of radius 0.6 cannot fit the 4 m square
  params.layout_tries = 3;
  params.placement_tries = 5;
  CudaBatchEnv gpu(params, 16, 1);
  EXPECT_THROW(gpu.reset(nullptr), std::runtime_error);
}

}  // namespace
}  // namespace ir2l::sim::cuda
