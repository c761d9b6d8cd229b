// A small rollout exported with RolloutWriter, checked by h5py (check_rollout.py) and the C++ reader.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "io/rollout_reader.h"
#include "tests/io/rollout_test_util.h"

namespace ir2l::io {
namespace {

using testing::have_h5py;
using testing::temp_path;

TEST(RolloutExport, EpisodesModeCheckedByH5py) {
  const sim::TaskParams params = testing::small_task(50);
  const int worlds = 8, episodes = 2;
  const std::string path = temp_path("export.h5");
  std::filesystem::remove(path);
  {
    RolloutWriterOptions o = testing::writer_options(path, worlds, params);
    o.max_episodes = episodes;
    o.flush_every = 7;  // flushes that do not line up with the episodes
    o.compress = 4;
    o.seed = 11;
    RolloutWriter writer(o);
    testing::random_rollout(params, worlds, 11, writer, 0);
    writer.finish();
    EXPECT_EQ(writer.committed_transitions(), worlds * episodes * 50);
    EXPECT_EQ(writer.committed_episodes(), worlds * episodes);
  }
  // the C++ reader
  RolloutFile f = open_rollout(path);
  EXPECT_TRUE(f.complete());
  EXPECT_FALSE(f.opened_swmr());
  EXPECT_EQ(f.schema_version(), 1);
  ASSERT_EQ(f.num_transitions(), worlds * episodes * 50);
  EXPECT_EQ(f.num_episodes(), worlds * episodes);
  EXPECT_EQ(nlohmann::json::parse(f.observation_layout()).size(), 9u);
  EXPECT_TRUE(nlohmann::json::parse(f.config())["test"].get<bool>());
  EXPECT_EQ(f.shape("observations"), (std::vector<uint64_t>{800, 92}));
  const auto env_ids = f.read_int32("env_ids");
  const auto steps = f.read_int32("steps");
  const auto terminals = f.read_uint8("terminals");
  const auto timeouts = f.read_uint8("timeouts");
  // step-major then env: row t * worlds + w (no early episode ends in Task Goal at 50 steps)
  for (size_t r = 0; r < env_ids.size(); ++r) {
    EXPECT_EQ(env_ids[r], static_cast<int32_t>(r % worlds));
    EXPECT_EQ(steps[r], static_cast<int32_t>((r / worlds) % 50));
    EXPECT_EQ(terminals[r], steps[r] == 49 ? 1 : 0);
    EXPECT_EQ(timeouts[r], terminals[r]);
  }
  if (!have_h5py()) GTEST_SKIP() << "/usr/bin/python3 with h5py is not available";
  const std::string cmd = "/usr/bin/python3 " IR2L_IO_TEST_DIR "/check_rollout.py " + path + " --worlds 8 --episodes 2";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::filesystem::remove(path);
}

TEST(RolloutExport, StepsModeUncompressed) {
  const sim::TaskParams params = testing::small_task(30);
  const int worlds = 5;  // not a multiple of the SIMD block
  const std::string path = temp_path("steps.h5");
  std::filesystem::remove(path);
  {
    RolloutWriter writer(testing::writer_options(path, worlds, params));
    testing::random_rollout(params, worlds, 3, writer, 75);  // 2.5 episodes per world
    writer.finish();
  }
  RolloutFile f = open_rollout(path);
  EXPECT_EQ(f.num_transitions(), 75 * worlds);
  EXPECT_EQ(f.num_episodes(), 2 * worlds);  // the unfinished third episodes are not indexed
  if (!have_h5py()) GTEST_SKIP() << "/usr/bin/python3 with h5py is not available";
  const std::string cmd = "/usr/bin/python3 " IR2L_IO_TEST_DIR "/check_rollout.py " + path + " --worlds 5";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ir2l::io

namespace ir2l::io {
namespace {

// Every observation and next observation in the file is bit-identical to what the env wrote: the
// writer's tiled transpose (16 worlds at a time, 37 worlds = two full tiles and a partial one) and
// its terminal-observation patch at episode ends, checked row by row against a copy kept here.
TEST(RolloutExport, ObservationRowsAreTheEnvsExactly) {
  const sim::TaskParams params = testing::small_task(30);
  const int worlds = 37, steps = 75;
  const std::string path = testing::temp_path("rows.h5");
  std::filesystem::remove(path);
  sim::BatchEnv env(params, worlds, 5, {1, sim::StepMode::fast});
  const auto stride = static_cast<size_t>(env.stride());
  AlignedVector<float> obs(sim::kObsDim * stride), term(sim::kObsDim * stride), actions(2 * stride, 0.0f),
      reward(stride), cost(stride);
  std::vector<uint8_t> done(stride);
  std::vector<float> want_obs, want_next;  // [row][92], row = t * worlds + w
  auto append = [&](std::vector<float>& v, const float* src, int w) {
    for (int f = 0; f < sim::kObsDim; ++f) v.push_back(src[static_cast<size_t>(f) * stride + static_cast<size_t>(w)]);
  };
  {
    RolloutWriter writer(testing::writer_options(path, worlds, params));
    env.reset(obs.data());
    const sim::StepOutput out{obs.data(), reward.data(), cost.data(), done.data(), term.data(), nullptr};
    writer.begin(obs.data(), env.state());
    for (int t = 0; t < steps; ++t) {
      for (int w = 0; w < worlds; ++w) append(want_obs, obs.data(), w);
      for (int w = 0; w < worlds; ++w) {
        const auto b = CounterRng(5, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
        actions[static_cast<size_t>(w)] = uniform01(b.v[0]) * 2.0f - 1.0f;
        actions[stride + static_cast<size_t>(w)] = uniform01(b.v[1]) * 2.0f - 1.0f;
      }
      env.step(actions.data(), out);
      for (int w = 0; w < worlds; ++w) append(want_next, done[static_cast<size_t>(w)] ? term.data() : obs.data(), w);
      writer.record(step_record(out, actions.data(), env.state()));
    }
    writer.finish();
  }
  RolloutFile f = open_rollout(path);
  const auto got_obs = f.read_float("observations");
  const auto got_next = f.read_float("next_observations");
  ASSERT_EQ(got_obs.size(), want_obs.size());
  ASSERT_EQ(got_next.size(), want_next.size());
  size_t obs_diff = 0, next_diff = 0;
  for (size_t i = 0; i < want_obs.size(); ++i) {
    obs_diff += got_obs[i] != want_obs[i];
    next_diff += got_next[i] != want_next[i];
  }
  EXPECT_EQ(obs_diff, 0u);
  EXPECT_EQ(next_diff, 0u);
  // episode ends at t = 29 and 59: there the next observation is the terminal one, not the reset one
  const size_t row = 29 * worlds + 3;
  bool differs = false;
  for (size_t k = 0; k < sim::kObsDim; ++k)
    differs |= got_next[row * sim::kObsDim + k] != got_obs[(row + worlds) * sim::kObsDim + k];
  EXPECT_TRUE(differs);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ir2l::io
