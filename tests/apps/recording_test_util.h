// Helpers of the recording tests (metrics.h5, recorded rollouts, the pipeline's plots): a temporary
// folder per test, the ir2l binary run in it, files read back.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace ir2l::apps::testing {

namespace fs = std::filesystem;

struct RunResult {
  int code = -1;
  std::string out, err;
};

class RecordingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ir2l_rec_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // `env` is put before the command (VAR=value ...)
  RunResult ir2l(const std::string& args, const std::string& env = "") const {
    const std::string out = path("stdout.txt"), err = path("stderr.txt");
    const std::string cmd = env + (env.empty() ? "" : " ") + IR2L_BINARY + " " + args + " >" + out + " 2>" + err;
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  }

  // (public: the tests' free helpers use them)
 public:
  static std::string slurp(const std::string& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  static std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    return cells;
  }

  // progress.csv: header and rows
  static void read_csv(const std::string& p, std::vector<std::string>& header, std::vector<std::vector<double>>& rows) {
    std::ifstream in(p);
    std::string line;
    ASSERT_TRUE(static_cast<bool>(std::getline(in, line))) << p;
    header = split(line);
    rows.clear();
    while (std::getline(in, line)) {
      std::vector<double> r;
      for (const std::string& c : split(line)) r.push_back(std::strtod(c.c_str(), nullptr));
      rows.push_back(r);
    }
  }

 protected:
  fs::path dir_;
};

// the settings of a run that takes a fraction of a second: 4 worlds x 200 steps, 3x16 towers
inline const char* kQuickRun =
    "--set worlds=4 --set steps_per_update=200 --set episode_steps=200 --set network.hidden_width=16 "
    "--set final_eval_episodes=2 --set status_every=0";

inline bool have_plotting_python() {
  return std::system("/usr/bin/python3 -c 'import numpy, h5py, matplotlib' >/dev/null 2>&1") == 0;
}

}  // namespace ir2l::apps::testing
