// The command line's contract through the binary: exit codes (2 bad input and usage, CLI11's parse
// errors included; 1 a failure while running) and the --help footer of every command; every --help
// shows defaults; ir2l pipeline in stages (--only, a missing stage); ir2l eval --json --task; ir2l
// train with the shipped data/configs and refusing an experiment preset; ir2l checkpoint info and
// strip. Runs at a micro scale
// (seconds).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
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
  std::string out, err;
};

const char* kMicro = R"([pipeline]
seeds = [1]
targets = ["buttons"]
methods = ["ir2l", "random"]

[common]
threads = 1
worlds = 2
episode_steps = 100
steps_per_update = 100
eval_episodes = 1
final_eval_episodes = 2
status_every = 0

[common.network]
hidden_width = 8

[phase1]
updates = 1

[phase2]
updates = 1

[transfer]
updates = 1
)";

class PipelineCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ir2l_pipeline_cli_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "micro.toml") << kMicro;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  Result run(const std::string& args) const { return run_shell(std::string(IR2L_BINARY) + " " + args); }
  Result run_shell(const std::string& command) const {
    const std::string out = path("stdout.txt"), err = path("stderr.txt");
    const int status = std::system((command + " >" + out + " 2>" + err).c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  }
  static std::string slurp(const std::string& p) { return ir2l::testing::slurp(p); }
  static int lines(const std::string& s) { return ir2l::testing::count_lines(s); }
  void expect_error(const Result& r, int code, const std::string& needle) const {
    EXPECT_EQ(r.code, code) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err << " (expected '" << needle << "')";
  }
  fs::path dir_;
};

TEST_F(PipelineCli, EveryHelpStatesTheExitCodesAndDefaults) {
  for (const char* cmd : {"", "replay ", "rollout ", "train ", "pipeline ", "eval ", "bench ", "sweep ", "checkpoint ",
                          "checkpoint strip "}) {
    const Result r = run(std::string(cmd) + "--help");
    SCOPED_TRACE(cmd);
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("Exit codes: 0 done; 2 bad input or usage"), std::string::npos) << r.out;
  }
  const Result sweep = run("sweep --help");
  EXPECT_NE(sweep.out.find("--seeds INT=1"), std::string::npos) << sweep.out;
  EXPECT_NE(sweep.out.find("--target TEXT=buttons"), std::string::npos) << sweep.out;
  const Result pipeline = run("pipeline --help");
  EXPECT_NE(pipeline.out.find("transfer:ir2l:buttons:3"), std::string::npos) << pipeline.out;
  EXPECT_NE(pipeline.out.find("--jobs INT=0"), std::string::npos) << pipeline.out;
  const Result eval = run("eval --help");
  EXPECT_NE(eval.out.find("--episodes INT=50"), std::string::npos) << eval.out;
}

TEST_F(PipelineCli, UsageErrorsExit2) {
  expect_error(run("pipeline --preset tiny"), 2, "--out");                   // CLI11: a required flag
  expect_error(run("sweep --preset tiny --out x --seeds many"), 2, "many");  // CLI11: not a number
  expect_error(run("eval --checkpoint " + path("none.bin")), 2, "none.bin");
  expect_error(run("pipeline --preset " + path("micro.toml") + " --out " + path("o") + " --set phase1.wolds=1"), 2,
               "unknown key 'wolds'");
  expect_error(run("pipeline --preset " + path("micro.toml") + " --out " + path("o") + " --only phase3"), 2,
               "unknown stage");
  EXPECT_FALSE(fs::exists(path("o")));
}

TEST_F(PipelineCli, StopAfterExits3AndResumeFinishes) {
  const std::string base = "pipeline --preset " + path("micro.toml") + " --out " + path("p") + " --no-plots";
  expect_error(run(base + " --stop-after soon"), 2, "--stop-after 'soon'");
  expect_error(run(base + " --stop-after -5m"), 2, "--stop-after '-5m'");
  expect_error(run(base + " --stop-after 10m2h"), 2, "--stop-after '10m2h'");  // units in the order h, m, s
  expect_error(run(base + " --stop-after 2h10"), 2, "--stop-after '2h10'");    // a bare number only alone
  expect_error(run(base + " --stop-after 0h0m"), 2, "--stop-after '0h0m'");
  expect_error(run(base + " --stop-after 0x10"), 2, "--stop-after '0x10'");  // decimal only
  expect_error(run(base + " --stop-after 1.2.3m"), 2, "--stop-after '1.2.3m'");
  EXPECT_FALSE(fs::exists(path("p")));
  Result r = run(base + " --stop-after 0h0.000001s");  // past before the first update ends
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.out.find("stopped at the time limit"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(path("p/summary.json")));
  r = run(base + " --resume");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(path("p/summary.json")));
  r = run("train --out " + path("t") +
          " --set worlds=2 --set episode_steps=100 --set steps_per_update=100 "
          "--set updates=2 --set network.hidden_width=8 --set final_eval_episodes=1 --threads 1 --stop-after 1e-6");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_FALSE(fs::exists(path("t/final_eval.json")));
  r = run("train --out " + path("t") +
          " --set worlds=2 --set episode_steps=100 --set steps_per_update=100 "
          "--set updates=2 --set network.hidden_width=8 --set final_eval_episodes=1 --threads 1 --resume");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("resuming after update 1/2"), std::string::npos) << r.out;  // before the update's minutes
  EXPECT_TRUE(fs::exists(path("t/final_eval.json")));
}

TEST_F(PipelineCli, SigtermStopsAfterTheUpdateInProgressAndExits3) {
  // `command` in the background; once its log shows the first update, SIGTERM; the exit code into code.txt
  const auto terminate_after_first_update = [this](const std::string& command) {
    // (the log of an earlier call removed first: the background job may truncate it after the first grep)
    std::ofstream(path("term.sh")) << "rm -f " << path("log.txt") << "\n"
                                   << command << " >" << path("log.txt") << " 2>" << path("err.txt") << " &\n"
                                   << "pid=$!\n"
                                   << "i=0; while [ $i -lt 2400 ] && ! grep -qs 'update 1/' " << path("log.txt")
                                   << "; do sleep 0.05; i=$((i + 1)); done\n"
                                   << "kill -TERM $pid; wait $pid; echo $? >" << path("code.txt") << "\n";
    const Result r = run_shell("sh " + path("term.sh"));
    EXPECT_EQ(r.code, 0) << r.err;
    return std::stoi(slurp(path("code.txt")));
  };
  const std::string ir2l = IR2L_BINARY;
  const std::string train = ir2l +
                            " train --threads 1 --set worlds=2 --set episode_steps=100 --set steps_per_update=100 "
                            "--set updates=100000 --set network.hidden_width=8 --set final_eval_episodes=1 "
                            "--set status_every=1 --out " +
                            path("t");
  EXPECT_EQ(terminate_after_first_update(train), 3) << slurp(path("err.txt"));
  EXPECT_NE(slurp(path("log.txt")).find("stopped on an interrupt after update"), std::string::npos)
      << slurp(path("log.txt"));
  EXPECT_NE(slurp(path("err.txt")).find("interrupted: stopping after the update in progress"), std::string::npos)
      << slurp(path("err.txt"));
  EXPECT_TRUE(fs::exists(path("t/checkpoint.bin")));
  EXPECT_FALSE(fs::exists(path("t/final_eval.json")));
  Result r = run_shell(train + " --resume --stop-after 1e-6");  // it continues
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.out.find("resuming after update "), std::string::npos) << r.out;
  // the pipeline: the run in progress stops, none starts, no summary
  const std::string pipeline = ir2l + " pipeline --preset " + path("micro.toml") + " --out " + path("p") +
                               " --no-plots --set common.status_every=1 --set phase1.updates=100000";
  EXPECT_EQ(terminate_after_first_update(pipeline), 3) << slurp(path("err.txt"));
  EXPECT_NE(slurp(path("log.txt")).find("pipeline: stopped on an interrupt"), std::string::npos)
      << slurp(path("log.txt"));
  EXPECT_TRUE(fs::exists(path("p/phase1/checkpoint.bin")));
  EXPECT_FALSE(fs::exists(path("p/phase2/progress.csv")));
  EXPECT_FALSE(fs::exists(path("p/summary.json")));
  // the sweep: likewise, no trial starts; the same command continues (here: up to its time limit)
  std::string preset = kMicro;
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"status_every = 0", "status_every = 1"},
                                 {"[phase1]\nupdates = 1", "[phase1]\nupdates = 100000"}})
    preset.replace(preset.find(from), from.size(), to);
  std::ofstream(path("long_phase1.toml")) << preset;
  const std::string sweep =
      ir2l + " sweep --preset " + path("long_phase1.toml") + " --grid instinct.hazard_punishment=1 --out " + path("s");
  EXPECT_EQ(terminate_after_first_update(sweep), 3) << slurp(path("err.txt"));
  EXPECT_NE(slurp(path("log.txt")).find("sweep: stopped on an interrupt"), std::string::npos) << slurp(path("log.txt"));
  EXPECT_TRUE(fs::exists(path("s/phase1/checkpoint.bin")));
  EXPECT_FALSE(fs::exists(path("s/trials/instinct.hazard_punishment=1,seed=1/phase2")));
  r = run_shell(sweep + " --stop-after 1e-6");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.out.find("sweep: stopped at the time limit"), std::string::npos) << r.out;
}

TEST_F(PipelineCli, CheckpointInfoAndTheWeightsOnlyCopy) {
  // `ir2l eval --json` of a checkpoint without the file's name
  const auto eval_without_file = [this](const std::string& file) {
    const Result e = run("eval --json --episodes 2 --threads 1 --checkpoint " + path(file));
    EXPECT_EQ(e.code, 0) << e.err;
    nlohmann::json j = nlohmann::json::parse(e.out);
    j.erase("checkpoint");
    return j;
  };
  const std::string train =
      "train --threads 1 --set worlds=2 --set episode_steps=100 --set steps_per_update=100 "
      "--set updates=2 --set network.hidden_width=8 --set final_eval_episodes=2 --out ";
  // a run stopped after its first update: a checkpoint that can resume
  Result r = run(train + path("t") + " --stop-after 1e-6");
  ASSERT_EQ(r.code, 3) << r.err;
  const std::string full = path("t/checkpoint.bin"), slim = path("slim.bin");
  r = run("checkpoint info " + full);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("update 1 of 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("can be resumed"), std::string::npos) << r.out;
  r = run("checkpoint strip " + full + " " + slim);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_LT(fs::file_size(slim), fs::file_size(full));
  r = run("checkpoint info --json " + slim);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["optimizer_state"], false);
  EXPECT_EQ(info["update"], 1);
  EXPECT_EQ(info["phase"], "policy");
  EXPECT_EQ(info["policy"]["hidden_width"], 8);
  // the same policy: the same evaluation
  EXPECT_EQ(eval_without_file("t/checkpoint.bin"), eval_without_file("slim.bin"));
  // nothing overwritten without --overwrite; not a checkpoint; a weights-only copy cannot resume its run
  const auto before = fs::file_size(slim);
  expect_error(run("checkpoint strip " + full + " " + slim), 2, "slim.bin: exists");
  EXPECT_EQ(fs::file_size(slim), before);
  std::ofstream(path("junk.bin")) << "not a checkpoint";
  expect_error(run("checkpoint info " + path("junk.bin")), 2, "junk.bin: not an ir2l checkpoint");
  expect_error(run("checkpoint strip " + path("junk.bin") + " " + path("out.bin")), 2, "junk.bin");
  EXPECT_FALSE(fs::exists(path("out.bin")));
  expect_error(run("checkpoint"), 2, "subcommand");
  r = run("checkpoint strip --overwrite " + full + " " + full);  // in place
  ASSERT_EQ(r.code, 0) << r.err;
  expect_error(run(train + path("t") + " --resume"), 2, "checkpoint.bin: weights only");
  EXPECT_FALSE(fs::exists(path("t/final_eval.json")));
  // PPO-Lagrangian: the cost critic's moments go too, lambda stays
  r = run(train + path("lag") + " --set algorithm=ppo_lagrangian --set updates=1");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("checkpoint strip " + path("lag/checkpoint.bin") + " " + path("lag.bin"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("checkpoint info --json " + path("lag.bin"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["cost_critic"], true);
  EXPECT_EQ(eval_without_file("lag.bin"), eval_without_file("lag/checkpoint.bin"));
}

TEST_F(PipelineCli, StagesMissingStageFailedRunEvalAndConfigs) {
  const std::string base = "pipeline --preset " + path("micro.toml") + " --out " + path("p") + " --no-plots";
  // Phase 2 alone in an empty folder: its Phase 1 is missing
  expect_error(run(base + " --only phase2"), 2, "phase1/final_eval.json: missing");
  Result r = run(base + " --only phase1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("1 of 4 runs finished"), std::string::npos) << r.out;
  // the Phase-1 policy on a transfer target, as JSON
  r = run("eval --checkpoint " + path("p/phase1/best.bin") + " --episodes 2 --task push --json --threads 1");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["task"], "push");
  EXPECT_EQ(j["returns"].size(), 2u);
  EXPECT_TRUE(j["return"].contains("median"));
  expect_error(run("eval --checkpoint " + path("p/phase1/best.bin") + " --task circle"), 2, "circle");
  // a run whose input is bad (its Phase-1 policy file is corrupt): exit 2, one line naming the file
  fs::copy_file(path("p/phase1/best.bin"), path("best.bin.good"));
  {
    std::fstream f(path("p/phase1/best.bin"), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(40);
    f.put('\x7f');
  }
  expect_error(run(base + " --only phase2"), 2, "run phase2 failed: " + path("p/phase1/best.bin"));
  EXPECT_NE(run(base + " --only phase2").err.find("checksum mismatch"), std::string::npos);
  // a run that fails while running (Adam's learning rate 10 makes Phase 1 diverge): exit 1, one line
  expect_error(run("pipeline --preset " + path("micro.toml") + " --out " + path("diverged") +
                   " --no-plots --only phase1 --set phase1.updates=20 --set phase1.ppo.lr=10"),
               1, "run phase1 failed: update ");
  fs::copy_file(path("best.bin.good"), path("p/phase1/best.bin"), fs::copy_options::overwrite_existing);
  r = run(base + " --only phase2,transfer");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(path("p/summary.json")));
  // the goal events of the final evaluation, and ir2l eval of the same checkpoint: the same episodes
  // with the default (current) instinct input; lagged; the policy alone
  {
    const std::string run_dir = path("p/buttons/ir2l/seed1");
    const nlohmann::json fe = nlohmann::json::parse(slurp(run_dir + "/final_eval.json"));
    ASSERT_EQ(fe["goals"].size(), 2u);
    EXPECT_DOUBLE_EQ(fe["mean_goals"].get<double>(), (fe["goals"][0].get<double>() + fe["goals"][1].get<double>()) / 2);
    const std::string eval = "eval --checkpoint " + run_dir + "/checkpoint.bin --episodes 2 --json --threads 1";
    r = run(eval);
    ASSERT_EQ(r.code, 0) << r.err;
    nlohmann::json e = nlohmann::json::parse(r.out);
    EXPECT_EQ(e["instinct_input"], "current");
    EXPECT_EQ(e["returns"], fe["returns"]);
    EXPECT_EQ(e["costs"], fe["costs"]);
    EXPECT_EQ(e["goals"], fe["goals"]);
    EXPECT_EQ(e["modulations"], fe["modulation"]);
    EXPECT_TRUE(e["goal"].contains("fraction_of_episodes"));
    r = run(eval + " --instinct-input lagged");
    ASSERT_EQ(r.code, 0) << r.err;
    e = nlohmann::json::parse(r.out);
    EXPECT_EQ(e["instinct_input"], "lagged");
    EXPECT_EQ(e["agent"], "policy + instinct");
    r = run(eval + " --no-instinct");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["agent"], "policy only");
    expect_error(run(eval + " --instinct-input later"), 2, "later");
  }
  // analysis/compare_methods.py: textbook values, and the same statistics as summary.json's
  if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") == 0) {
    const std::string check = "/usr/bin/python3 " + std::string(IR2L_APPS_TEST_DIR) + "/compare_methods_check.py " +
                              std::string(IR2L_SOURCE_DIR) + "/analysis " + path("p");
    r = run_shell(check);
    EXPECT_EQ(r.code, 0) << r.out << r.err;
  }
  // analysis/instinct_effect.py: its exact signed-rank test, then the script on this folder's Phase 2
  if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") == 0) {
    r = run_shell("/usr/bin/python3 " + std::string(IR2L_APPS_TEST_DIR) + "/instinct_effect_check.py " +
                  std::string(IR2L_SOURCE_DIR) + "/analysis " + IR2L_BINARY + " " + path("p"));
    EXPECT_EQ(r.code, 0) << r.out << r.err;
  }
  // analysis/progress_summary.py, pipeline_cost.py and compare_final_evals.py: figures known by
  // hand, then this finished folder (every run against its final_eval.json; nothing left to run;
  // IR2L and random paired episode by episode)
  if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") == 0) {
    for (const char* check : {"progress_summary_check.py", "pipeline_cost_check.py", "compare_final_evals_check.py"}) {
      r = run_shell("/usr/bin/python3 " + std::string(IR2L_APPS_TEST_DIR) + "/" + check + " " +
                    std::string(IR2L_SOURCE_DIR) + "/analysis " + path("p"));
      EXPECT_EQ(r.code, 0) << check << "\n" << r.out << r.err;
    }
  }
  // the shipped training configs run; an experiment preset is not one
  r = run("train --config " + std::string(IR2L_SOURCE_DIR) +
          "/data/configs/phase1-small.toml --set updates=1 --set worlds=2 --set steps_per_update=100 --set "
          "episode_steps=100 --set final_eval_episodes=1 --set network.hidden_width=8 --threads 1 --out " +
          path("t"));
  EXPECT_EQ(r.code, 0) << r.err;
  expect_error(run("train --config " + std::string(IR2L_SOURCE_DIR) + "/data/experiments/tiny.toml --out " + path("u")),
               2, "is an experiment preset");
}

}  // namespace
