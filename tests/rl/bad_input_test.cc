// Bad input: unknown keys, out-of-range values, corrupt / truncated / mismatched checkpoints, an
// existing output folder, a run folder another process is training. Each gives an error naming the
// key or file and leaves no run folder (or the one there untouched).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/dir_lock.h"
#include "rl/checkpoint.h"
#include "rl/trainer.h"
#include "test_util.h"
#include "tests/csv_table.h"

namespace ir2l::rl {
namespace {

template <class E, class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(BadInput, UnknownKeysAndWrongTypesAreNamed) {
  TrainConfig c;
  EXPECT_NE(error_of<ConfigError>([&] {
              apply_toml(c, "learning_rate = 1\n", "x.toml");
            }).find("x.toml:1: unknown key 'learning_rate'"),
            std::string::npos);
  EXPECT_NE(error_of<ConfigError>([&] { apply_toml(c, "[ppo]\nlrr = 1\n", "x.toml"); }).find("'ppo.lrr'"),
            std::string::npos);
  EXPECT_NE(error_of<ConfigError>([&] { apply_toml(c, "worlds = \"many\"\n", "x.toml"); }).find("'worlds'"),
            std::string::npos);
  EXPECT_NE(error_of<ConfigError>([&] { apply_toml(c, "worlds = 2.5\n", "x.toml"); }).find("integer"),
            std::string::npos);
  EXPECT_NE(error_of<ConfigError>([&] { apply_setting(c, "nope=1"); }).find("unknown key 'nope'"), std::string::npos);
  EXPECT_NE(error_of<ConfigError>([&] { apply_setting(c, "task=mars"); }).find("'task'"), std::string::npos);
  EXPECT_NE(error_of<ConfigError>([&] { apply_setting(c, "ppo.lr"); }).find("key=value"), std::string::npos);
  EXPECT_NE(error_of<ConfigError>([&] { apply_toml(c, "worlds = [\n", "broken.toml"); }).find("broken.toml"),
            std::string::npos);
}

TEST(BadInput, OutOfRangeValuesAreNamed) {
  TrainConfig c;
  EXPECT_NE(error_of<ConfigError>([&] { apply_setting(c, "ppo.lr=-0.001"); }).find("'ppo.lr'"), std::string::npos);
  EXPECT_NE(
      error_of<ConfigError>([&] { apply_setting(c, "worlds=0"); }).find("'worlds': value 0 out of range [1, 1048576]"),
      std::string::npos);
  EXPECT_NE(error_of<ConfigError>([&] {
              apply_setting(c, "instinct.hazard_punishment=-1");
            }).find("'instinct.hazard_punishment'"),
            std::string::npos);
  EXPECT_NE(error_of<ConfigError>([&] { apply_setting(c, "hazard_penalty=-2"); }).find("'hazard_penalty'"),
            std::string::npos);
  c.worlds = 0;  // set in code: caught by validate
  EXPECT_NE(error_of<ConfigError>([&] { validate(c); }).find("'worlds'"), std::string::npos);
  // a float key at a bound that no float holds exactly: the float nearest it is accepted, below it not
  TrainConfig e;
  apply_setting(e, "ppo.adam_eps=1e-20");
  EXPECT_NO_THROW(validate(e));
  EXPECT_NO_THROW(apply_setting(e, "ppo.adam_eps=9.99999968e-21"));  // as config.toml writes it back
  EXPECT_NE(error_of<ConfigError>([&] { apply_setting(e, "ppo.adam_eps=9e-21"); }).find("'ppo.adam_eps'"),
            std::string::npos);
  TrainConfig d;
  d.phase = "instinct";
  EXPECT_NE(error_of<ConfigError>([&] { validate(d); }).find("'policy_checkpoint'"), std::string::npos);
}

TEST(BadInput, BadConfigLeavesNoRunFolder) {
  TrainConfig c = test::tiny_config();
  c.ppo.lr = -1;
  TrainOptions o;
  o.out_dir = test::temp_dir("bad_config");
  EXPECT_THROW(train(c, o), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(o.out_dir));
  c = test::tiny_config();
  c.instinct_checkpoint = "/nonexistent/instinct.bin";
  EXPECT_NE(error_of<CheckpointError>([&] { train(c, o); }).find("/nonexistent/instinct.bin"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(o.out_dir));
}

class CheckpointFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = test::temp_dir("checkpoints");
    std::filesystem::create_directories(dir);
    TrainConfig c = test::tiny_config();
    Agent a = build_agent(c);
    RunState s;
    s.config_text = to_toml(c);
    s.adam.reset(*a.policy);
    good = dir + "/good.bin";
    save_checkpoint(good, a, s);
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  void TearDown() override { std::filesystem::remove_all(dir); }
  std::string write(const std::string& name, const std::string& data) {
    const std::string p = dir + "/" + name;
    std::ofstream(p, std::ios::binary) << data;
    return p;
  }
  std::string load_error(const std::string& p) {
    return error_of<CheckpointError>([&] {
      Agent a;
      RunState s;
      load_checkpoint(p, a, s);
    });
  }
  std::string dir, good, bytes;
};

TEST_F(CheckpointFiles, RoundTripLoads) {
  Agent a;
  RunState s;
  EXPECT_NO_THROW(load_checkpoint(good, a, s));
  EXPECT_TRUE(a.policy.has_value());
}

TEST_F(CheckpointFiles, CorruptTruncatedAndForeignFilesAreRefused) {
  std::string corrupt = bytes;
  corrupt[corrupt.size() / 2] = static_cast<char>(corrupt[corrupt.size() / 2] ^ 0x5a);
  const std::string pc = write("corrupt.bin", corrupt);
  EXPECT_NE(load_error(pc).find(pc + ": checksum mismatch"), std::string::npos);
  const std::string pt = write("truncated.bin", bytes.substr(0, bytes.size() - 100));
  EXPECT_NE(load_error(pt).find("truncated"), std::string::npos);
  const std::string pf = write("foreign.bin", "hello world, not a checkpoint at all");
  EXPECT_NE(load_error(pf).find("bad magic"), std::string::npos);
  std::string v2 = bytes;
  v2[8] = 2;
  const std::string pv = write("version.bin", v2);
  EXPECT_NE(load_error(pv).find("version 2"), std::string::npos);
  EXPECT_NE(load_error(dir + "/missing.bin").find("cannot open"), std::string::npos);
}

TEST_F(CheckpointFiles, MismatchedNetworkIsRefused) {
  // a policy checkpoint (no instinct) given as the instinct; a 3x16 policy given to a 3x32 config
  TrainConfig c = test::tiny_config();
  c.instinct_checkpoint = good;
  EXPECT_NE(error_of<CheckpointError>([&] { build_agent(c); }).find("holds no instinct"), std::string::npos);
  TrainConfig d = test::tiny_config();
  d.network.hidden_width = 32;
  d.policy_checkpoint = good;
  EXPECT_NE(error_of<CheckpointError>([&] { build_agent(d); }).find("differs from the config"), std::string::npos);
}

TEST(BadInput, ExistingOutputFolderNeedsOverwrite) {
  TrainConfig c = test::tiny_config();
  c.updates = 1;
  TrainOptions o;
  o.out_dir = test::temp_dir("existing");
  train(c, o);
  EXPECT_NE(error_of<OutputError>([&] { train(c, o); }).find("exists (pass --overwrite"), std::string::npos);
  o.overwrite = true;
  EXPECT_NO_THROW(train(c, o));
  // a folder that is not a run folder is never overwritten
  const std::string other = test::temp_dir("not_a_run");
  std::filesystem::create_directories(other);
  std::ofstream(other + "/thesis.tex") << "precious";
  o.out_dir = other;
  EXPECT_THROW(train(c, o), OutputError);
  EXPECT_TRUE(std::filesystem::exists(other + "/thesis.tex"));
  std::filesystem::remove_all(other);
  std::filesystem::remove_all(test::temp_dir("existing"));
}

// a second process on one run folder (two pipelines or sweeps over one folder) would write over
// the first one's files: refused before the folder is read or written, whatever the options
TEST(BadInput, ARunFolderInUseIsRefusedUntouched) {
  TrainConfig c = test::tiny_config();
  c.updates = 2;
  TrainOptions o;
  o.out_dir = test::temp_dir("in_use");
  o.deadline = std::chrono::steady_clock::now();  // stopped after update 1: resumable
  train(c, o);
  const std::string progress = ir2l::testing::slurp(o.out_dir + "/progress.csv");
  DirLock other;  // the other process's hold
  ASSERT_TRUE(other.try_lock(o.out_dir));
  ASSERT_TRUE(other.held());
  o.deadline = std::chrono::steady_clock::time_point::max();
  for (const bool resume : {true, false}) {
    o.resume = resume;
    o.overwrite = !resume;
    EXPECT_NE(error_of<OutputError>([&] { train(c, o); }).find("in_use: in use: another process is training this run"),
              std::string::npos);
    EXPECT_EQ(ir2l::testing::slurp(o.out_dir + "/progress.csv"), progress);
    EXPECT_FALSE(std::filesystem::exists(o.out_dir + "/final_eval.json"));
  }
  other.release();
  o.resume = true;
  o.overwrite = false;
  EXPECT_FALSE(train(c, o).stopped);  // the lock goes with its holder
  std::filesystem::remove_all(o.out_dir);
}

}  // namespace
}  // namespace ir2l::rl
