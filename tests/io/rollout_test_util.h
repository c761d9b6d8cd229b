// Helpers of the rollout file tests: a small random-policy rollout recorded with RolloutWriter.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include "common/philox.h"
#include "io/rollout_writer.h"
#include "sim/batch_env.h"

namespace ir2l::io::testing {

inline std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("ir2l_io_" + std::to_string(::getpid()) + "_" + name)).string();
}

// The crash tests' child: this test binary run again with only `filter`, the write end of a pipe in
// the environment variable `fd_var` and `path` in `path_var`; the parent reads the child's progress
// reports from `read_fd` and kills it. pid < 0: fork or pipe failed.
struct TestChild {
  pid_t pid = -1;
  int read_fd = -1;
};
inline TestChild spawn_test_child(const char* filter, const char* fd_var, const char* path_var,
                                  const std::string& path) {
  int fds[2];
  if (::pipe(fds) != 0) return {};
  const std::string fd_s = std::to_string(fds[1]);
  const std::string gtest_filter = std::string("--gtest_filter=") + filter;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    ::setenv(fd_var, fd_s.c_str(), 1);
    ::setenv(path_var, path.c_str(), 1);
    ::execl("/proc/self/exe", "ir2l_io_tests", gtest_filter.c_str(), static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  ::close(fds[1]);
  if (pid < 0) {
    ::close(fds[0]);
    return {};
  }
  return {pid, fds[0]};
}

inline bool have_h5py() { return std::system("/usr/bin/python3 -c 'import h5py' >/dev/null 2>&1") == 0; }

inline sim::TaskParams small_task(int num_steps = 50) {
  sim::TaskParams p = sim::default_task_params(sim::Task::goal);
  p.num_steps = num_steps;
  return p;
}

// random actions as `ir2l rollout --policy random`; `steps` > 0 bounds the batch steps, else runs
// until writer.episodes_done(); after_step(t) is called after each record()
inline void random_rollout(const sim::TaskParams& params, int worlds, uint64_t seed, RolloutWriter& writer, int steps,
                           const std::function<void(int)>& after_step = {}) {
  sim::BatchEnv env(params, worlds, seed, {1, sim::StepMode::fast});
  const auto stride = static_cast<size_t>(env.stride());
  AlignedVector<float> obs(sim::kObsDim * stride), term(sim::kObsDim * stride), actions(2 * stride, 0.0f),
      reward(stride), cost(stride);
  std::vector<uint8_t> done(stride);
  env.reset(obs.data());
  const sim::StepOutput out{obs.data(), reward.data(), cost.data(), done.data(), term.data(), nullptr};
  writer.begin(obs.data(), env.state());
  for (int t = 0; steps > 0 ? t < steps : !writer.episodes_done(); ++t) {
    for (int w = 0; w < worlds; ++w) {
      const auto b = CounterRng(seed, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
      actions[static_cast<size_t>(w)] = uniform01(b.v[0]) * 2.0f - 1.0f;
      actions[stride + static_cast<size_t>(w)] = uniform01(b.v[1]) * 2.0f - 1.0f;
    }
    env.step(actions.data(), out);
    writer.record(step_record(out, actions.data(), env.state()));
    if (after_step) after_step(t);
  }
}

inline RolloutWriterOptions writer_options(const std::string& path, int worlds, const sim::TaskParams& params) {
  RolloutWriterOptions o;
  o.path = path;
  o.num_worlds = worlds;
  o.stride = (worlds + sim::kBlock - 1) / sim::kBlock * sim::kBlock;
  o.episode_length = params.num_steps;
  o.config_json = R"({"test": true})";
  o.git_revision = "test";
  return o;
}

}  // namespace ir2l::io::testing
