// The ir2l binary on good and bad input: bad input gives one line on stderr naming the problem and
// its place, exit code 2, and no output file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/csv_table.h"

namespace {

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string err;
  std::string out;
};

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ir2l_cli_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(path(name)) << text; }

  Result run(const std::string& args) const {
    const std::string err = path("stderr.txt"), out = path("stdout.txt");
    const std::string cmd = std::string(IR2L_BINARY) + " " + args + " >" + out + " 2>" + err;
    const int status = std::system(cmd.c_str());
    Result r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(err), slurp(out)};
    return r;
  }
  static std::string slurp(const std::string& p) { return ir2l::testing::slurp(p); }
  static int lines(const std::string& s) { return ir2l::testing::count_lines(s); }
  // no output and no temporary left behind in the folder
  bool only_inputs_left(std::initializer_list<std::string> inputs) const {
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (name == "stderr.txt" || name == "stdout.txt") continue;
      bool is_input = false;
      for (const auto& i : inputs) is_input |= name == i;
      if (!is_input) return false;
    }
    return true;
  }
  void expect_usage_error(const Result& r, const std::string& needle) const {
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos)
        << "stderr: " << r.err << " (expected to mention '" << needle << "')";
  }

  fs::path dir_;
};

TEST_F(Cli, HelpListsCommandsAndDefaults) {
  const Result top = run("--help");
  EXPECT_EQ(top.code, 0);
  EXPECT_NE(top.out.find("replay"), std::string::npos);
  EXPECT_NE(top.out.find("rollout"), std::string::npos);
  const Result rollout = run("rollout --help");
  EXPECT_EQ(rollout.code, 0);
  EXPECT_NE(rollout.out.find("16384"), std::string::npos);  // the default of --worlds is shown
}

TEST_F(Cli, VersionNamesTheRevisionAndTheVectorIsa) {
  // "ir2l VERSION REVISION ISA": results/paper/piece.sh reads the third and fourth fields
  const Result r = run("--version");
  EXPECT_EQ(r.code, 0);
  std::istringstream in(r.out);
  std::string name, version, revision, isa, rest;
  in >> name >> version >> revision >> isa;
  EXPECT_EQ(name, "ir2l");
  EXPECT_FALSE(revision.empty());
  EXPECT_TRUE(isa == "avx512" || isa == "avx2" || isa == "scalar") << r.out;
  EXPECT_FALSE(in >> rest) << r.out;
}

TEST_F(Cli, ReplayWritesHeaderStepZeroAndOneRowPerAction) {
  write("a.csv", "1,0\n1,0\n0.5,-0.5\n");
  const Result r = run("replay --task goal --actions " + path("a.csv") + " --out " + path("t.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(path("t.csv"));
  std::string header, row0;
  std::getline(in, header);
  std::getline(in, row0);
  EXPECT_EQ(header.rfind("step,x,y,yaw,vx,vy,wz,box_x,box_y,box_yaw,reward,cost,obs_0,", 0), 0u);
  EXPECT_NE(header.find(",obs_91"), std::string::npos);
  EXPECT_EQ(row0.rfind("0,0,0,0,0,0,0,", 0), 0u) << row0;  // Task Goal: robot at rest at the origin
  int rows = 2;
  std::string line;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 1 + 1 + 3);
}

TEST_F(Cli, ReplayPlacesRobotAndBox) {
  write("a.csv", "0,0\n");
  const Result r = run("replay --task push --actions " + path("a.csv") + " --out " + path("t.csv") +
                       " --robot 1.5,-0.5,0.25 --box 2,1,0");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(path("t.csv"));
  std::string header, row0;
  std::getline(in, header);
  std::getline(in, row0);
  EXPECT_EQ(row0.rfind("0,1.5,-0.5,0.25,0,0,0,2,1,0,", 0), 0u) << row0;
}

TEST_F(Cli, ReplayRefusesToOverwriteWithoutFlag) {
  write("a.csv", "1,0\n");
  write("t.csv", "precious\n");
  const Result r = run("replay --actions " + path("a.csv") + " --out " + path("t.csv"));
  expect_usage_error(r, "--overwrite");
  EXPECT_EQ(slurp(path("t.csv")), "precious\n");
  EXPECT_EQ(run("replay --actions " + path("a.csv") + " --out " + path("t.csv") + " --overwrite").code, 0);
  EXPECT_NE(slurp(path("t.csv")), "precious\n");
}

TEST_F(Cli, UnknownTask) {
  write("a.csv", "1,0\n");
  expect_usage_error(run("replay --task circle --actions " + path("a.csv") + " --out " + path("t.csv")), "circle");
  EXPECT_TRUE(only_inputs_left({"a.csv"}));
  expect_usage_error(run("rollout --task circle --worlds 4 --steps 2"), "circle");
}

TEST_F(Cli, MalformedActionsNameFileAndLine) {
  const struct {
    const char* text;
    const char* needle;
  } cases[] = {
      {"1,0\n0.5,abc\n", "a.csv:2"},     // non-numeric
      {"1,0\n1,0\n1,2,3\n", "a.csv:3"},  // wrong column count
      {"1\n", "a.csv:1"},                // too few columns
      {"nan,0\n", "a.csv:1"},            // NaN
      {"0,inf\n", "a.csv:1"},            // inf
      {"1,0\n,\n", "a.csv:2"},           // empty fields
  };
  for (const auto& c : cases) {
    write("a.csv", c.text);
    SCOPED_TRACE(c.text);
    expect_usage_error(run("replay --actions " + path("a.csv") + " --out " + path("t.csv")), c.needle);
    EXPECT_TRUE(only_inputs_left({"a.csv"}));
  }
}

TEST_F(Cli, BadPoses) {
  write("a.csv", "1,0\n");
  expect_usage_error(run("replay --actions " + path("a.csv") + " --out " + path("t.csv") + " --robot 1,2"), "--robot");
  expect_usage_error(run("replay --actions " + path("a.csv") + " --out " + path("t.csv") + " --box 1,x,0"), "--box");
  EXPECT_TRUE(only_inputs_left({"a.csv"}));
}

TEST_F(Cli, UnreadableAndUnwritablePaths) {
  expect_usage_error(run("replay --actions " + path("missing.csv") + " --out " + path("t.csv")), "missing.csv");
  write("a.csv", "1,0\n");
  expect_usage_error(run("replay --actions " + path("a.csv") + " --out " + path("no/such/dir/t.csv")), "t.csv");
  expect_usage_error(
      run("replay --preset " + path("nope.toml") + " --actions " + path("a.csv") + " --out " + path("t.csv")),
      "nope.toml");
  EXPECT_TRUE(only_inputs_left({"a.csv"}));
}

TEST_F(Cli, BadWorldAndStepCounts) {
  expect_usage_error(run("rollout --worlds 0 --steps 10"), "--worlds");
  expect_usage_error(run("rollout --worlds -3 --steps 10"), "--worlds");
  expect_usage_error(run("rollout --worlds 4 --steps 0"), "--steps");
  expect_usage_error(run("rollout --worlds many"), "--worlds");
  expect_usage_error(run("rollout --policy smart --worlds 4 --steps 2"), "smart");
}

TEST_F(Cli, RolloutReportsThroughput) {
  const Result r = run("rollout --task buttons --worlds 64 --steps 20 --threads 1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("env steps/s"), std::string::npos) << r.out;
}

TEST_F(Cli, BenchJsonHasEveryFigureAtTinySize) {
  const Result r =
      run("bench --json --threads 1 --worlds 32 --env-steps 2 --batch 32 --repeats 1 --bandwidth-mib 8 "
          "--train-updates 1 --paper-steps 4 --log-worlds 16 --log-steps 5 --log-repeats 1 --log-dir " +
          dir_.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"machine", "workload", "env_steps_per_s", "dense_512x512_tanh_samples_per_s",
                          "inference_samples_per_s", "ppo_update_sample_epochs_per_s"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_GT(j["machine"]["fma_peak_gflops"].get<double>(), 0);
  EXPECT_GT(j["machine"]["memory_bandwidth_gbytes_per_s"].get<double>(), 0);
  for (const char* task : {"goal", "buttons", "push"}) {
    const auto& e = j["env_steps_per_s"][task];
    EXPECT_GT(e["fast"].get<double>(), 0) << task;
    EXPECT_GT(e["plain"].get<double>(), 0) << task;
    EXPECT_NEAR(e["ratio"].get<double>(), e["fast"].get<double>() / e["plain"].get<double>(), 1e-9);
  }
  for (const char* key : {"inference_samples_per_s", "ppo_update_sample_epochs_per_s"}) {
    EXPECT_GT(j[key]["fast"].get<double>(), 0);
    EXPECT_GT(j[key]["fraction_of_fma_peak"].get<double>(), 0);
  }
  EXPECT_EQ(j["workload"]["env_worlds"].get<int>(), 32);
  for (const char* size : {"small", "paper"}) {
    const auto& e = j["training_samples_per_s"][size];
    EXPECT_GT(e["fast"].get<double>(), 0) << size;
    EXPECT_GT(e["plain"].get<double>(), 0) << size;
    EXPECT_NEAR(e["ratio"].get<double>(), e["fast"].get<double>() / e["plain"].get<double>(), 1e-9) << size;
    EXPECT_GT(e["fraction_of_fma_peak"].get<double>(), 0) << size;
  }
  const auto& h = j["hdf5_logging"];
  EXPECT_GT(h["plain_write_mbytes_per_s"].get<double>(), 0);
  for (const char* k : {"random_policy", "agent_3x64", "agent_3x512"}) {
    const auto& e = h[k];
    EXPECT_GT(e["steps_per_s_with_logging"].get<double>(), 0) << k;
    EXPECT_GT(e["steps_per_s_without_logging"].get<double>(), 0) << k;
    EXPECT_NEAR(e["overhead"].get<double>(), 1 - e["ratio"].get<double>(), 1e-12) << k;
    EXPECT_NEAR(e["mbytes_per_run"].get<double>(), 16 * 5 * 822 / 1e6, 1e-9) << k;  // 822 bytes per transition
    EXPECT_GT(e["fraction_of_plain_write"].get<double>(), 0) << k;
  }
  EXPECT_TRUE(only_inputs_left({}));  // the logging files are removed
}

TEST_F(Cli, BenchRejectsBadSizes) {
  expect_usage_error(run("bench --worlds 0"), "must be > 0");
  expect_usage_error(run("bench --tasks goal,circle --worlds 16 --env-steps 1 --repeats 1"), "circle");
}

}  // namespace
