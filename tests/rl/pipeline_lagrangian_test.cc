// The pipeline's "lagrangian" method: with only random and lagrangian it runs no stage; its runs
// train PPO-Lagrangian without the hazard penalty; --only transfer:lagrangian selects them; the
// summary and the "statistics" block carry it; a pipeline.json written before the lagrangian keys
// existed still resumes (a missing key counts as its default), a changed key still does not.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "rl/pipeline.h"
#include "rl/train_config.h"
#include "test_util.h"
#include "tests/csv_table.h"

namespace ir2l::rl {
namespace {
namespace fs = std::filesystem;
using ir2l::testing::slurp;
using nlohmann::json;

std::string preset_text(const std::string& methods) {
  return test::micro_preset(
      "[pipeline]\nseeds = [1, 2]\nstage_seed = 1000\njobs = 2\ntargets = [\"buttons\"]\nmethods = " + methods + "\n");
}

std::string error_of(const PipelineOptions& o) {
  try {
    run_pipeline(o);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

class PipelineLagrangian : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = test::temp_dir("pipeline_lagrangian");
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  PipelineOptions options(const std::string& methods, const std::string& out) {
    const fs::path preset = fs::path(root_) / (out + ".toml");
    std::ofstream(preset) << preset_text(methods);
    PipelineOptions o;
    o.preset = preset.string();
    o.out_dir = (fs::path(root_) / out).string();
    return o;
  }
  std::string root_;
};

TEST_F(PipelineLagrangian, RunsWithoutStagesAndResumesAnOlderFolder) {
  PipelineOptions o = options(R"(["random", "lagrangian"])", "baselines");
  const PipelineReport r = run_pipeline(o);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(r.runs.size(), 4u);  // 2 methods x 2 seeds, no stage
  const fs::path out(o.out_dir);
  for (const char* stage : {"phase1", "phase2", "pretrain"}) EXPECT_FALSE(fs::exists(out / stage)) << stage;
  TrainConfig lag, rnd;
  apply_toml(lag, slurp(out / "buttons/lagrangian/seed1/config.toml"), "lagrangian config");
  apply_toml(rnd, slurp(out / "buttons/random/seed1/config.toml"), "random config");
  EXPECT_EQ(lag.algorithm, "ppo_lagrangian");
  EXPECT_EQ(lag.hazard_penalty, 0.0f);  // the hazard is the cost, not a penalty
  EXPECT_EQ(lag.lagrangian.cost_limit, 25.0f);
  EXPECT_EQ(rnd.algorithm, "ppo");
  EXPECT_EQ(rnd.hazard_penalty, 1.0f);
  EXPECT_NE(slurp(out / "buttons/lagrangian/seed1/progress.csv").find("Lagrangian/Lambda"), std::string::npos);
  EXPECT_EQ(slurp(out / "buttons/random/seed1/progress.csv").find("Lagrangian/"), std::string::npos);
  const json s = json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(s["results"]["buttons"]["lagrangian"]["training_collisions"]["per_seed"].size(), 2u);

  // pipeline.json of a build before the lagrangian keys: the keys missing count as their defaults
  json old = json::parse(slurp(out / "pipeline.json"));
  for (auto& [name, run] : old["runs"].items())
    for (const char* k : {"algorithm", "lagrangian.cost_limit", "lagrangian.lambda_init", "lagrangian.lambda_lr",
                          "lagrangian.lambda_max"})
      run.erase(k);
  // (a default-valued key stays accepted; the lagrangian runs' algorithm differs from the default, so
  // only the random runs' entries can stand for an older folder: keep the lagrangian runs' keys)
  json kept = json::parse(slurp(out / "pipeline.json"));
  for (const char* run : {"buttons/lagrangian/seed1", "buttons/lagrangian/seed2"}) old["runs"][run] = kept["runs"][run];
  std::ofstream(out / "pipeline.json") << old.dump(2);
  PipelineOptions again = o;
  again.resume = true;
  EXPECT_EQ(error_of(again), "(no error)");
  // pipeline.json of a build before config values were written as config.toml writes them: a float
  // key's 1.0 as "1"; the same experiment
  json plain = old;
  int rewritten = 0;
  for (auto& [name, run] : plain["runs"].items())
    for (auto& [k, v] : run.items()) {
      const std::string t = v.get<std::string>();
      if (t.size() > 2 && t.compare(t.size() - 2, 2, ".0") == 0) {
        v = t.substr(0, t.size() - 2);
        ++rewritten;
      }
    }
  ASSERT_GT(rewritten, 0);
  std::ofstream(out / "pipeline.json") << plain.dump(2);
  EXPECT_EQ(error_of(again), "(no error)");
  // a key of an older folder that differs from this experiment is still refused
  old["runs"]["buttons/random/seed1"]["ppo.lr"] = "0.5";
  std::ofstream(out / "pipeline.json") << old.dump(2);
  const std::string e = error_of(again);
  EXPECT_NE(e.find("run buttons/random/seed1: key 'ppo.lr' is 0.5 there"), std::string::npos) << e;
}

TEST_F(PipelineLagrangian, OnlySelectsTheMethodAndTheStatisticsCompareIt) {
  PipelineOptions o = options(R"(["ir2l", "lagrangian"])", "with_ir2l");
  o.only = {"transfer:lagrangian:buttons:2"};
  PipelineReport r = run_pipeline(o);
  EXPECT_EQ(r.selected, 1);
  EXPECT_FALSE(r.complete);
  const fs::path out(o.out_dir);
  EXPECT_TRUE(fs::exists(out / "buttons/lagrangian/seed2/final_eval.json"));
  EXPECT_FALSE(fs::exists(out / "phase1"));  // the lagrangian runs need no stage
  o.only = {"transfer:lagrangian:push"};
  EXPECT_NE(error_of(o).find("no such run"), std::string::npos);
  o.only.clear();
  o.resume = true;
  r = run_pipeline(o);
  ASSERT_TRUE(r.complete);
  const json s = json::parse(slurp(out / "summary.json"));
  const json& b = s["statistics"]["buttons"]["lagrangian"]["training_collisions"];
  EXPECT_EQ(b["ir2l"]["per_seed"].size(), 2u);
  EXPECT_EQ(b["baseline"]["n"].get<int>(), 2);
  EXPECT_FALSE(s["statistics"]["buttons"].contains("random"));
}

// a folder of an experiment without the method continues with a preset that adds it: only the new
// runs train, pipeline.json is widened; dropping a method is still another experiment
TEST_F(PipelineLagrangian, AnOlderFolderGainsTheMethod) {
  PipelineOptions o = options(R"(["random"])", "grows");
  ASSERT_TRUE(run_pipeline(o).complete);
  const fs::path out(o.out_dir);
  const std::string random_progress = slurp(out / "buttons/random/seed1/progress.csv");
  PipelineOptions more = options(R"(["random", "lagrangian"])", "grows_more");
  more.out_dir = o.out_dir;
  more.resume = true;
  PipelineReport r = run_pipeline(more);
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.trained, 2);  // the two lagrangian seeds
  EXPECT_EQ(slurp(out / "buttons/random/seed1/progress.csv"), random_progress);
  const json doc = json::parse(slurp(out / "pipeline.json"));
  EXPECT_EQ(doc["pipeline"]["methods"], json({"random", "lagrangian"}));
  EXPECT_EQ(doc["runs"]["buttons/lagrangian/seed2"]["algorithm"], "ppo_lagrangian");
  const json s = json::parse(slurp(out / "summary.json"));
  EXPECT_TRUE(s["results"]["buttons"].contains("lagrangian"));
  r = run_pipeline(more);
  EXPECT_EQ(r.trained, 0);
  // fewer methods than the folder's: refused, naming the key
  o.resume = true;
  const std::string e = error_of(o);
  EXPECT_NE(e.find("key 'pipeline.methods' is [\"random\",\"lagrangian\"] there, [\"random\"] here"), std::string::npos)
      << e;
}

TEST_F(PipelineLagrangian, PresetsMayNotSetTheAlgorithm) {
  PipelineOptions o = options(R"(["random", "lagrangian"])", "algorithm_set");
  std::ofstream(o.preset, std::ios::app) << "\n[buttons]\nalgorithm = \"ppo_lagrangian\"\n";
  const std::string e = error_of(o);
  EXPECT_NE(e.find("key 'buttons.algorithm': set by the procedure itself"), std::string::npos) << e;
  o = options(R"(["random", "ppo_lag"])", "bad_method");
  EXPECT_NE(error_of(o).find("methods are ir2l, random, pretrained and lagrangian"), std::string::npos);
}

}  // namespace
}  // namespace ir2l::rl
