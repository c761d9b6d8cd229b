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
