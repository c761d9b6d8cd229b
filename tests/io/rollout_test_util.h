// Helpers of the rollout file tests: a small random-policy rollout recorded with RolloutWriter.
#pragma once

#include <poll.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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

// the child's next progress report into *value, waiting at most `timeout_s`: "" when it came, else
// what went wrong: the child ended, or it reported nothing in time; then it is killed, and the
// message says where each of its threads waited (/proc/PID/task/TID: wchan, syscall, the top of
// the kernel stack where readable), so that a hang is a quick failure that can be read
inline std::string read_report(const TestChild& child, int64_t* value, int timeout_s = 120) {
  pollfd p{child.read_fd, POLLIN, 0};
  int ready = 0;
  do {
    ready = ::poll(&p, 1, timeout_s * 1000);
  } while (ready < 0 && errno == EINTR);
  if (ready == 1) {
    if (::read(child.read_fd, value, sizeof *value) == static_cast<ssize_t>(sizeof *value)) return "";
    return "the child ended early";
  }
  const auto lines = [](const std::filesystem::path& f, int n) {
    std::ifstream in(f);
    std::string out, line;
    for (int k = 0; k < n && std::getline(in, line); ++k) out += (k ? " | " : "") + line;
    return out.empty() ? std::string("?") : out;
  };
  std::string where = "the child reported nothing for " + std::to_string(timeout_s) + " s; its threads:";
  std::error_code ec;
  for (const auto& t : std::filesystem::directory_iterator("/proc/" + std::to_string(child.pid) + "/task", ec))
    where += " [" + t.path().filename().string() + ": wchan " + lines(t.path() / "wchan", 1) + ", syscall " +
             lines(t.path() / "syscall", 1) + ", stack " + lines(t.path() / "stack", 4) + "]";
  ::kill(child.pid, SIGKILL);
  ::waitpid(child.pid, nullptr, 0);
  return where;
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
