// A writer killed with SIGKILL mid-run: the file opens (C++ reader and h5py) and holds at least
// every completed flush, consistent with a replay of the recorded actions.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "io/rollout_reader.h"
#include "tests/io/rollout_test_util.h"

namespace ir2l::io {
namespace {

constexpr int kWorlds = 8;
constexpr int kFlushEvery = 3;
constexpr uint64_t kSeed = 5;

// the child: run by the parent as this executable with IR2L_CRASH_CHILD set; writes the committed
// transition count to the pipe after each flush and runs until killed
TEST(RolloutCrash, Child) {
  const char* fd_env = std::getenv("IR2L_CRASH_CHILD_FD");
  const char* path = std::getenv("IR2L_CRASH_CHILD_PATH");
  if (!fd_env || !path) GTEST_SKIP() << "only run as the child of RolloutCrash.KilledWriterLeavesCommittedData";
  const int fd = std::atoi(fd_env);
  const sim::TaskParams params = testing::small_task(20);
  RolloutWriterOptions o = testing::writer_options(path, kWorlds, params);
  o.flush_every = kFlushEvery;
  o.seed = kSeed;
  RolloutWriter writer(o);
  int64_t reported = 0;
  testing::random_rollout(params, kWorlds, kSeed, writer, 1 << 30, [&](int) {
    if (writer.flushes() > reported) {
      reported = writer.flushes();
      const int64_t committed = writer.committed_transitions();
      if (::write(fd, &committed, sizeof committed) != sizeof committed) std::_Exit(3);
    }
  });
}

// kills the child `delay_us` after its 25th flush (between flushes, mid-write or mid-flush)
void kill_and_check(int delay_us) {
  SCOPED_TRACE("kill " + std::to_string(delay_us) + " us after the 25th flush");
  const std::string path = testing::temp_path("crash.h5");
  std::filesystem::remove(path);
  const testing::TestChild child =
      testing::spawn_test_child("RolloutCrash.Child", "IR2L_CRASH_CHILD_FD", "IR2L_CRASH_CHILD_PATH", path);
  ASSERT_GE(child.pid, 0);
  const pid_t pid = child.pid;
  // wait for 25 flushes (75 batch steps: several episodes of 20 steps), then kill mid-run
  int64_t committed = 0;
  for (int k = 0; k < 25; ++k) {
    const std::string failed = testing::read_report(child, &committed);
    ASSERT_TRUE(failed.empty()) << failed;
  }
  if (delay_us > 0) ::usleep(static_cast<useconds_t>(delay_us));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(child.read_fd);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  ASSERT_GE(committed, 25 * kFlushEvery * kWorlds);

  RolloutFile f = open_rollout(path);
  EXPECT_FALSE(f.complete());
  EXPECT_TRUE(f.opened_swmr());  // the killed writer left the SWMR-write flag set
  const int64_t T = f.num_transitions();
  ASSERT_GE(T, committed);
  ASSERT_EQ(T % kWorlds, 0);
  EXPECT_GE(static_cast<int64_t>(f.shape("observations")[0]), T);

  // replay the recorded actions: observations, rewards and costs agree exactly
  const auto obs = f.read_float("observations");
  const auto next = f.read_float("next_observations");
  const auto act = f.read_float("actions");
  const auto rew = f.read_float("rewards");
  const auto cst = f.read_float("costs");
  const auto term = f.read_uint8("terminals");
  const auto ret = f.read_double("episodes/return");
  const auto len = f.read_int32("episodes/length");
  EXPECT_EQ(f.num_episodes(), (T / kWorlds / 20) * kWorlds);
  for (int32_t l : len) EXPECT_EQ(l, 20);
  sim::BatchEnv env(testing::small_task(20), kWorlds, kSeed, {1, sim::StepMode::fast});
  const auto stride = static_cast<size_t>(env.stride());
  AlignedVector<float> o(sim::kObsDim * stride), tobs(sim::kObsDim * stride), a(2 * stride), r(stride), c(stride);
  std::vector<uint8_t> d(stride);
  env.reset(o.data());
  const sim::StepOutput out{o.data(), r.data(), c.data(), d.data(), tobs.data(), nullptr};
  int mismatches = 0;
  for (int64_t t = 0; t < T / kWorlds; ++t) {
    for (size_t w = 0; w < kWorlds; ++w) {
      const size_t row = static_cast<size_t>(t) * kWorlds + w;
      for (size_t k = 0; k < sim::kObsDim; ++k) mismatches += obs[row * sim::kObsDim + k] != o[k * stride + w];
      a[w] = act[row * 2];
      a[stride + w] = act[row * 2 + 1];
    }
    env.step(a.data(), out);
    for (size_t w = 0; w < kWorlds; ++w) {
      const size_t row = static_cast<size_t>(t) * kWorlds + w;
      mismatches += rew[row] != r[w];
      mismatches += cst[row] != c[w];
      mismatches += term[row] != d[w];
      const float* n = d[w] ? tobs.data() : o.data();
      for (size_t k = 0; k < sim::kObsDim; ++k) mismatches += next[row * sim::kObsDim + k] != n[k * stride + w];
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_FALSE(ret.empty());

  if (testing::have_h5py()) {
    const std::string cmd = "/usr/bin/python3 " IR2L_IO_TEST_DIR "/check_rollout.py " + path +
                            " --worlds 8 --partial " + std::to_string(committed);
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  std::filesystem::remove(path);
}

TEST(RolloutCrash, KilledWriterLeavesCommittedData) {
  for (int delay_us : {0, 300, 2000, 9000}) kill_and_check(delay_us);
}

}  // namespace
}  // namespace ir2l::io
