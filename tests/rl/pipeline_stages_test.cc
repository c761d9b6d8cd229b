// The pipeline in stages at the sweep-smoke scale (3x16 towers, 4 worlds, 2 updates a run, 2 seeds):
// --only stages, then --shard 1/2 and 2/2 on copies of that folder (two machines), gathered and run
// again give the figures of one whole run; weights-only checkpoints start Phase 2 and the transfer
// runs; a missing or foreign earlier stage is one error naming the file; --resume compares the
// resolved configuration (threads and jobs may differ); a stopped run goes on before a new one
// starts; --set; the "statistics" block.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "rl/checkpoint.h"
#include "rl/experiment_preset.h"
#include "rl/pipeline.h"
#include "rl/train_config.h"
#include "test_util.h"
#include "tests/csv_table.h"

namespace ir2l::rl {
namespace {
namespace fs = std::filesystem;
using ir2l::testing::slurp;
using nlohmann::json;

const std::string kPreset = test::micro_preset(
    "# a pipeline at the sweep-smoke scale\n[pipeline]\nseeds = [1, 2]\nstage_seed = 1000\njobs = 2\n");

json read_json(const fs::path& p) { return json::parse(slurp(p)); }

// a run's figures without its wall time
json figures(const fs::path& run) {
  json j = read_json(run / "final_eval.json");
  j.erase("wall_s");
  return j;
}

class PipelineStages : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(test::temp_dir("pipeline_stages"));
    fs::create_directories(*root_);
    std::ofstream(*root_ / "micro.toml") << kPreset;
    // the reference: the whole experiment in one go
    PipelineOptions o = options("whole");
    run_pipeline(o);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
  }
  static PipelineOptions options(const std::string& out) {
    PipelineOptions o;
    o.preset = (*root_ / "micro.toml").string();
    o.out_dir = (*root_ / out).string();
    return o;
  }
  static fs::path dir(const std::string& name) { return *root_ / name; }
  static std::string error_of(const PipelineOptions& o) {
    try {
      run_pipeline(o);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "(no error)";
  }
  static fs::path* root_;
};
fs::path* PipelineStages::root_ = nullptr;

const char* kRuns[] = {
    "phase1",         "phase2", "pretrain", "buttons/ir2l/seed1", "buttons/random/seed2", "push/pretrained/seed1",
    "push/ir2l/seed2"};

TEST_F(PipelineStages, StagesThenShardsOnTwoMachinesGiveTheWholeRunsFigures) {
  PipelineOptions o = options("staged");
  o.only = {"stages"};
  PipelineReport r = run_pipeline(o);
  EXPECT_EQ(r.selected, 3);
  EXPECT_FALSE(r.complete);
  EXPECT_FALSE(fs::exists(dir("staged") / "summary.json"));
  EXPECT_TRUE(fs::exists(dir("staged") / "phase2" / "checkpoint.bin"));
  EXPECT_FALSE(fs::exists(dir("staged") / "buttons"));
  // two machines: each gets a copy of the stages and runs its shard of the 12 transfer runs
  for (const char* shard : {"1/2", "2/2"}) {
    const std::string name = std::string("machine") + shard[0];
    fs::copy(dir("staged"), dir(name), fs::copy_options::recursive);
    PipelineOptions s = options(name);
    s.shard = shard;
    r = run_pipeline(s);
    EXPECT_EQ(r.selected, 6) << shard;
    EXPECT_EQ(r.trained, 6) << shard;
    EXPECT_FALSE(r.complete);
  }
  // gathered: every run folder in one place; running again trains nothing and writes the summary
  for (const char* m : {"machine1", "machine2"})
    for (const char* target : {"buttons", "push"})
      if (fs::exists(dir(m) / target))
        fs::copy(dir(m) / target, dir("staged") / target,
                 fs::copy_options::recursive | fs::copy_options::skip_existing);
  PipelineOptions again = options("staged");
  again.resume = true;
  r = run_pipeline(again);
  EXPECT_EQ(r.trained, 0);
  EXPECT_TRUE(r.complete);
  for (const char* run : kRuns) EXPECT_EQ(figures(dir("staged") / run), figures(dir("whole") / run)) << run;
  EXPECT_EQ(read_json(dir("staged") / "summary.json")["statistics"],
            read_json(dir("whole") / "summary.json")["statistics"]);
}

TEST_F(PipelineStages, StoppedAtTheTimeLimitAndResumedGivesTheWholeRunsFigures) {
  PipelineOptions o = options("limited");
  o.stop_after_s = 1e-9;  // past before any run starts: none does (a run stopped within is Trainer's test)
  PipelineReport r = run_pipeline(o);
  EXPECT_TRUE(r.stopped);
  EXPECT_FALSE(r.complete);
  EXPECT_FALSE(fs::exists(dir("limited") / "summary.json"));
  EXPECT_FALSE(fs::exists(dir("limited") / "phase1" / "final_eval.json"));
  PipelineOptions again = options("limited");
  again.resume = true;
  r = run_pipeline(again);
  EXPECT_FALSE(r.stopped);
  EXPECT_TRUE(r.complete);
  for (const char* run : kRuns) EXPECT_EQ(figures(dir("limited") / run), figures(dir("whole") / run)) << run;
}

TEST_F(PipelineStages, ShardsInOneFolderCompleteTheSummary) {
  PipelineOptions o = options("gather");
  o.only = {"phase1,phase2", "pretrain"};
  run_pipeline(o);
  PipelineReport r;
  for (const char* shard : {"1/3", "2/3", "3/3"}) {
    PipelineOptions s = options("gather");
    s.shard = shard;
    r = run_pipeline(s);
    EXPECT_EQ(r.trained, 4) << shard;
  }
  EXPECT_TRUE(r.complete);  // the last shard finished the experiment: the summary is written
  json a = read_json(dir("gather") / "summary.json"), b = read_json(dir("whole") / "summary.json");
  EXPECT_EQ(a["statistics"], b["statistics"]);
  EXPECT_EQ(a["results"]["push"]["ir2l"]["eval_reward"], b["results"]["push"]["ir2l"]["eval_reward"]);
  // an already finished run is reused, never retrained; --overwrite redoes just the selection
  PipelineOptions again = options("gather");
  again.only = {"transfer:random:push:2"};
  EXPECT_EQ(run_pipeline(again).trained, 0);
  again.overwrite = true;
  EXPECT_EQ(run_pipeline(again).trained, 1);
  EXPECT_EQ(figures(dir("gather") / "push/random/seed2"), figures(dir("whole") / "push/random/seed2"));
  // selectors that name nothing, or nothing known
  again.overwrite = false;
  again.only = {"transfer:ir2l:buttons:9"};
  EXPECT_NE(error_of(again).find("no such run"), std::string::npos);
  again.only = {"phase3"};
  EXPECT_NE(error_of(again).find("unknown stage"), std::string::npos);
  again.only = {"stages"};
  again.shard = "1/2";
  EXPECT_NE(error_of(again).find("no transfer run to shard"), std::string::npos);
  again.only = {};
  again.shard = "3/2";
  EXPECT_NE(error_of(again).find("--shard"), std::string::npos);
}

TEST_F(PipelineStages, WeightsOnlyCheckpointsStartPhase2AndTheTransferRuns) {
  // a committed results folder: of each stage only config.toml, final_eval.json and the checkpoint
  // the later runs read, without the optimizer's moments
  fs::create_directories(dir("slim"));
  fs::copy_file(dir("whole") / "pipeline.toml", dir("slim") / "pipeline.toml");
  for (const auto& [stage, file] : {std::pair<std::string, std::string>{"phase1", "best.bin"},
                                    {"phase2", "checkpoint.bin"},
                                    {"pretrain", "checkpoint.bin"}}) {
    fs::create_directories(dir("slim") / stage);
    for (const char* f : {"config.toml", "final_eval.json"})
      fs::copy_file(dir("whole") / stage / f, dir("slim") / stage / f);
    Agent agent;
    RunState state;
    load_checkpoint((dir("whole") / stage / file).string(), agent, state);
    strip_optimizer(state);  // ir2l checkpoint strip
    save_checkpoint((dir("slim") / stage / file).string(), agent, state);
    ASSERT_LT(fs::file_size(dir("slim") / stage / file), fs::file_size(dir("whole") / stage / file));
  }
  PipelineOptions o = options("slim");
  o.only = {"transfer:ir2l:buttons:1", "transfer:pretrained:push"};
  EXPECT_EQ(run_pipeline(o).trained, 3);
  for (const char* run : {"buttons/ir2l/seed1", "push/pretrained/seed1", "push/pretrained/seed2"})
    EXPECT_EQ(figures(dir("slim") / run), figures(dir("whole") / run)) << run;
  // and Phase 2 from a weights-only Phase-1 policy (phase1/best.bin alone)
  fs::remove_all(dir("slim") / "phase2");
  o.only = {"phase2"};
  EXPECT_EQ(run_pipeline(o).trained, 1);
  EXPECT_EQ(figures(dir("slim") / "phase2"), figures(dir("whole") / "phase2"));
}

TEST_F(PipelineStages, MissingOrForeignStagesAreNamed) {
  PipelineOptions o = options("missing");
  o.only = {"phase2"};
  std::string e = error_of(o);
  EXPECT_NE(e.find("phase1/final_eval.json: missing"), std::string::npos) << e;
  EXPECT_NE(e.find("--only phase1"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir("missing")));
  // a finished phase1 without the file Phase 2 reads
  fs::copy(dir("whole"), dir("nobest"), fs::copy_options::recursive);
  fs::remove(dir("nobest") / "phase1" / "best.bin");
  fs::remove_all(dir("nobest") / "phase2");
  o = options("nobest");
  o.only = {"phase2"};
  e = error_of(o);
  EXPECT_NE(e.find("phase1/best.bin: missing"), std::string::npos) << e;
  // a phase1 folder of another experiment (copied from a run with more updates)
  PipelineOptions other = options("other");
  other.sets = {"phase1.updates=3"};
  other.only = {"phase1"};
  run_pipeline(other);
  fs::create_directories(dir("foreign"));
  fs::copy_file(dir("whole") / "pipeline.toml", dir("foreign") / "pipeline.toml");
  fs::copy(dir("other") / "phase1", dir("foreign") / "phase1", fs::copy_options::recursive);
  o = options("foreign");
  o.only = {"phase2"};
  e = error_of(o);
  EXPECT_NE(e.find("phase1/config.toml: from another experiment"), std::string::npos) << e;
  EXPECT_NE(e.find("key 'updates' is 3 there, 2 here"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir("foreign") / "phase2"));
  // and a folder of another experiment as a whole
  o = options("other");
  o.only = {"phase2"};
  e = error_of(o);
  EXPECT_NE(e.find("holds a different experiment"), std::string::npos) << e;
  EXPECT_NE(e.find("run phase1: key 'updates' is 3 there, 2 here"), std::string::npos) << e;
}

TEST_F(PipelineStages, ResumeComparesTheResolvedConfiguration) {
  fs::copy(dir("whole"), dir("resumed"), fs::copy_options::recursive);
  const std::string summary = slurp(dir("resumed") / "summary.json");
  // other threads, other jobs, comments: the same experiment
  std::ofstream(dir("edited.toml")) << "# edited\n" << kPreset << "\n# more comments\n";
  PipelineOptions o = options("resumed");
  o.preset = dir("edited.toml").string();
  o.resume = true;
  o.jobs = 1;
  o.sets = {"common.threads=2"};
  const PipelineReport r = run_pipeline(o);
  EXPECT_EQ(r.trained, 0);
  EXPECT_EQ(slurp(dir("resumed") / "summary.json"), summary);  // nothing committed is rewritten
  // a key that changes a run: refused, naming run and key
  o.sets = {"phase2.instinct.hazard_punishment=7"};
  std::string e = error_of(o);
  EXPECT_NE(e.find("run phase2: key 'instinct.hazard_punishment' is 100.0 there, 7.0 here"), std::string::npos) << e;
  o.sets = {"pipeline.seeds=[1, 2, 3]"};
  e = error_of(o);
  EXPECT_NE(e.find("key 'pipeline.seeds' is [1,2] there, [1,2,3] here"), std::string::npos) << e;
  EXPECT_EQ(slurp(dir("resumed") / "summary.json"), summary);
}

TEST_F(PipelineStages, AStoppedRunWithoutItsCheckpointIsRefusedNotTrainedAgain) {
  // Phase 2 as a folder copied without its checkpoint: progress.csv and metrics, no final_eval.json
  fs::copy(dir("whole"), dir("lost"), fs::copy_options::recursive);
  fs::remove(dir("lost") / "phase2" / "final_eval.json");
  fs::remove(dir("lost") / "phase2" / "checkpoint.bin");
  const std::string progress = slurp(dir("lost") / "phase2" / "progress.csv");
  PipelineOptions o = options("lost");
  o.only = {"phase2"};
  o.resume = true;
  const std::string e = error_of(o);
  EXPECT_NE(
      e.find((dir("lost") / "phase2" / "checkpoint.bin").string() + ": missing: run phase2 stopped after update 2"),
      std::string::npos)
      << e;
  EXPECT_NE(e.find("--only phase2 --overwrite"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  o.only = {};  // the whole folder: the same refusal
  EXPECT_NE(error_of(o).find("missing: run phase2"), std::string::npos);
  EXPECT_EQ(slurp(dir("lost") / "phase2" / "progress.csv"), progress);
  // as the message says: trained again, the same figures
  o.only = {"phase2"};
  o.resume = false;
  o.overwrite = true;
  run_pipeline(o);
  EXPECT_EQ(figures(dir("lost") / "phase2"), figures(dir("whole") / "phase2"));
}

TEST_F(PipelineStages, AResumedPipelineGoesOnWithItsStoppedRunBeforeStartingANewOne) {
  // Phase 2 stopped with its checkpoint, pretraining not started: one worker resumes Phase 2 first,
  // though pretraining comes before it in the experiment's order
  fs::copy(dir("whole"), dir("order"), fs::copy_options::recursive);
  fs::remove(dir("order") / "phase2" / "final_eval.json");
  fs::remove_all(dir("order") / "pretrain");
  PipelineOptions o = options("order");
  o.only = {"phase2", "pretrain"};
  o.resume = true;
  o.jobs = 1;
  ::testing::internal::CaptureStdout();
  run_pipeline(o);
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::size_t phase2 = out.find("done (phase2)"), pretrain = out.find("done (pretrain)");
  ASSERT_NE(phase2, std::string::npos) << out;
  ASSERT_NE(pretrain, std::string::npos) << out;
  EXPECT_LT(phase2, pretrain) << out;
  for (const char* run : {"phase2", "pretrain"})
    EXPECT_EQ(figures(dir("order") / run), figures(dir("whole") / run)) << run;
}

TEST_F(PipelineStages, SummaryHasTheStatisticsBlock) {
  const json s = read_json(dir("whole") / "summary.json");
  for (const char* target : {"buttons", "push"})
    for (const char* baseline : {"random", "pretrained"})
      for (const char* fig : {"training_collisions", "eval_reward"}) {
        const json& b = s["statistics"][target][baseline][fig];
        SCOPED_TRACE(std::string(target) + " " + baseline + " " + fig);
        EXPECT_EQ(b["ir2l"]["per_seed"].size(), 2u);
        EXPECT_EQ(b["baseline"]["n"].get<int>(), 2);
        EXPECT_LE(b["ir2l"]["q25"].get<double>(), b["ir2l"]["median"].get<double>());
        const double p = b["mann_whitney"]["p_value"].get<double>();
        EXPECT_GE(p, 1.0 / 3.0);  // 2 and 2 values: the smallest exact two-sided p is 2 / C(4,2)
        EXPECT_LE(p, 1.0);
        EXPECT_TRUE(b["mann_whitney"]["exact"].get<bool>());
        EXPECT_LE(std::abs(b["mann_whitney"]["cliffs_delta"].get<double>()), 1.0);
      }
  // the keys other tools read are still there
  EXPECT_TRUE(s["results"]["buttons"]["ir2l"]["training_collisions"].contains("median"));
  EXPECT_TRUE(s["results"]["push"]["random"]["eval_reward"].contains("q75"));
  EXPECT_TRUE(s["comparison"]["buttons"].contains("ir2l_over_random_training_collisions"));
}

TEST(ExperimentPresetTest, SetOverridesAndRefusals) {
  ExperimentPreset p = ExperimentPreset::from_text(kPreset, "micro.toml");
  p.set("worlds=8");              // [common]
  p.set("phase2.ppo.lr=0.0005");  // after [phase2]
  p.set("pipeline.seeds=[4]");
  p.set("transfer.task_preset=");  // a string value
  EXPECT_EQ(p.phase1().worlds, 8);
  EXPECT_EQ(p.transfer("push", 4).worlds, 8);
  EXPECT_FLOAT_EQ(p.phase2("x", 1).ppo.lr, 0.0005f);
  EXPECT_FLOAT_EQ(p.phase1().ppo.lr, TrainConfig().ppo.lr);
  EXPECT_EQ(p.seeds, std::vector<std::uint64_t>{4});
  EXPECT_EQ(p.phase1().seed, 1000u);
  EXPECT_EQ(p.phase2("x", 1001).seed, 1001u);
  auto err = [&](const std::string& kv) {
    try {
      p.set(kv);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(err("phase1.wolds=3").find("unknown key 'wolds'"), std::string::npos);
  EXPECT_NE(err("phase1.seed=3").find("set by the procedure"), std::string::npos);
  EXPECT_NE(err("pipeline.seed=[1]").find("unknown key"), std::string::npos);
  EXPECT_NE(err("pipeline.seeds=[1,1]").find("given twice"), std::string::npos);
  EXPECT_NE(err("common.worlds=many").find("'worlds'"), std::string::npos);
  EXPECT_NE(err("nokey").find("expected SECTION.KEY=VALUE"), std::string::npos);
  // a section may not set the seed: one rule for pipeline and sweep
  try {
    ExperimentPreset::from_text("[phase1]\nseed = 5\n", "p.toml");
    ADD_FAILURE() << "a seed in [phase1] was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("p.toml:2: key 'phase1.seed'"), std::string::npos) << e.what();
  }
}

TEST(ExperimentPresetTest, ShippedTrainConfigsLoad) {
  for (const char* name : {"phase1-small.toml", "phase2-small.toml", "transfer-small.toml"}) {
    SCOPED_TRACE(name);
    const std::string path = std::string(IR2L_SOURCE_DIR) + "/data/configs/" + name;
    ASSERT_TRUE(fs::is_regular_file(path)) << path;
    const std::string text = slurp(path);
    TrainConfig c;
    ASSERT_NO_THROW(apply_toml(c, text, path));
    if (c.trains_instinct()) c.policy_checkpoint = "pending";
    EXPECT_NO_THROW(validate(c));
  }
  // and they are the small preset's stages
  const ExperimentPreset small("small");
  auto load = [](const char* name) {
    TrainConfig c;
    apply_toml(c, slurp(std::string(IR2L_SOURCE_DIR) + "/data/configs/" + name), name);
    return c;
  };
  const std::vector<std::string> ignore = {"threads", "policy_checkpoint", "instinct_checkpoint"};
  EXPECT_EQ(first_config_difference(load("phase1-small.toml"), small.phase1(), ignore), "");
  EXPECT_EQ(first_config_difference(load("phase2-small.toml"), small.phase2("", small.stage_seed + 1), ignore), "");
  EXPECT_EQ(first_config_difference(load("transfer-small.toml"), small.transfer("buttons", 1), ignore), "");
}

}  // namespace
}  // namespace ir2l::rl
