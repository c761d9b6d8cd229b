// The tiny preset end to end: every stage runs and summary.json has every method and target.
#include "rl/pipeline.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "common/atomic_file.h"
#include "rl/train_config.h"
#include "test_util.h"
#include "tests/csv_table.h"

namespace ir2l::rl {
namespace {

using ir2l::testing::slurp;

TEST(Pipeline, TinyPresetWritesSummary) {
  PipelineOptions o;
  o.preset = std::string(IR2L_SOURCE_DIR) + "/data/experiments/tiny.toml";
  o.out_dir = test::temp_dir("pipeline_tiny");
  run_pipeline(o);
  std::ifstream in(o.out_dir + "/summary.json");
  const auto s = nlohmann::json::parse(in);
  for (const char* target : {"buttons", "push"})
    for (const char* method : {"ir2l", "random", "pretrained"}) {
      const auto& r = s["results"][target][method];
      EXPECT_EQ(r["training_collisions"]["per_seed"].size(), 3u) << target << " " << method;
      EXPECT_EQ(r["eval_reward"]["n"].get<int>(), 3 * 8);
      EXPECT_TRUE(r["eval_reward"].contains("median"));
      EXPECT_TRUE(r["eval_collisions"].contains("mean"));
      EXPECT_TRUE(r["wall_s"].contains("total"));
    }
  // an existing pipeline folder needs --overwrite; --resume reuses the finished runs
  EXPECT_THROW(run_pipeline(o), OutputError);
  o.resume = true;
  EXPECT_NO_THROW(run_pipeline(o));
  // --resume with a changed preset would reuse runs of the old one: refused, naming the first
  // differing run and key, and the folder is left as it was (comments alone change nothing:
  // tests/rl/pipeline_stages_test.cc)
  const std::string summary_before = slurp(o.out_dir + "/summary.json");
  std::string text = slurp(o.preset);
  const std::string h10 = "hazard_penalty = 10.0";
  ASSERT_NE(text.find(h10), std::string::npos);
  text.replace(text.find(h10), h10.size(), "hazard_penalty = 9.0");
  const std::string edited = o.out_dir + "-edited.toml";
  std::ofstream(edited) << text;
  PipelineOptions changed = o;
  changed.preset = edited;
  try {
    run_pipeline(changed);
    ADD_FAILURE() << "resuming with another preset was accepted";
  } catch (const OutputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("holds a different experiment"), std::string::npos) << msg;
    EXPECT_NE(msg.find("run push/ir2l/seed1: key 'hazard_penalty' is 10.0 there, 9.0 here"), std::string::npos) << msg;
  }
  EXPECT_EQ(slurp(o.out_dir + "/summary.json"), summary_before);
  // and a folder that is not a pipeline's is not resumed into
  const std::string other = o.out_dir + "-other";
  std::filesystem::create_directories(other);
  std::ofstream(other + "/notes.txt") << "mine\n";
  PipelineOptions foreign = o;
  foreign.out_dir = other;
  EXPECT_THROW(run_pipeline(foreign), OutputError);
  EXPECT_EQ(slurp(other + "/notes.txt"), "mine\n");
  std::filesystem::remove_all(other);
  std::filesystem::remove(edited);
  std::filesystem::remove_all(o.out_dir);
}

TEST(Pipeline, BadPresetsAreNamed) {
  const std::string dir = test::temp_dir("pipeline_bad");
  std::filesystem::create_directories(dir);
  auto err = [&](const std::string& text) {
    std::ofstream(dir + "/p.toml") << text;
    PipelineOptions o;
    o.preset = dir + "/p.toml";
    o.out_dir = dir + "/out";
    try {
      run_pipeline(o);
    } catch (const std::exception& e) {
      EXPECT_FALSE(std::filesystem::exists(o.out_dir));
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(err("[phase3]\nupdates = 1\n").find("unknown section 'phase3'"), std::string::npos);
  EXPECT_NE(err("[common]\nworld = 3\n").find("unknown key 'world'"), std::string::npos);
  EXPECT_NE(err("[transfer]\nupdates = 0\n").find("'updates'"), std::string::npos);
  EXPECT_NE(err("[pipeline]\nseeds = []\n").find("pipeline.seeds"), std::string::npos);
  EXPECT_THROW(find_preset("no_such_preset"), ConfigError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ir2l::rl
