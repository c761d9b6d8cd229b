// ir2l sweep (rl/sweep.h) with the sweep-smoke preset: the table's contents against the trials' run
// folders, resume after a simulated kill, trials stopped on request part-way and continued in a
// moved folder (and a trial another process holds), sharding + merge, jobs run by another
// SweepSession (the MPI work queue's contract), and bad input.
#include "rl/sweep.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "common/atomic_file.h"
#include "common/dir_lock.h"
#include "rl/evaluate.h"
#include "rl/stop_request.h"
#include "rl/train_config.h"
#include "rl/trainer.h"
#include "test_util.h"
#include "tests/csv_table.h"

namespace ir2l::rl {
namespace {
namespace fs = std::filesystem;

using ir2l::testing::parse_csv;
using ir2l::testing::slurp;

// the table without the wall-time column (the only figure that differs between two runs)
std::string without_wall(const std::string& text) {
  auto rows = parse_csv(text);
  std::size_t wall = 0;
  for (std::size_t i = 0; i < rows[0].size(); ++i)
    if (rows[0][i] == "wall_s") wall = i;
  std::string out;
  for (auto& r : rows) {
    r.erase(r.begin() + static_cast<std::ptrdiff_t>(wall));
    for (std::size_t i = 0; i < r.size(); ++i) out += (i ? "," : "") + r[i];
    out += "\n";
  }
  return out;
}

SweepOptions smoke(const std::string& out) {
  SweepOptions o;
  o.preset = std::string(IR2L_SOURCE_DIR) + "/data/experiments/sweep-smoke.toml";
  o.grid = {"instinct.hazard_punishment=1,100", "instinct.activation_discount=0.1,0.3"};
  o.seeds = 1;
  o.out_dir = out;
  o.jobs = 2;
  o.quiet = true;
  return o;
}

double num(const std::string& s) { return std::stod(s); }

class Sweep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    plain_ = new std::string(test::temp_dir("sweep_plain_" + std::to_string(::getpid())));
    const SweepReport r = run_sweep(smoke(*plain_));
    ASSERT_EQ(r.trials_total, 4);
    ASSERT_EQ(r.trials_run, 4);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*plain_);
    delete plain_;
  }
  static std::string* plain_;
};
std::string* Sweep::plain_ = nullptr;

TEST_F(Sweep, TableMatchesTheTrialsRunFolders) {
  const fs::path dir(*plain_);
  const auto rows = parse_csv(slurp(dir / "sweep.csv"));
  ASSERT_EQ(rows.size(), 5u);  // header + 2x2 trials
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < rows[0].size(); ++i) col[rows[0][i]] = i;
  for (const char* c :
       {"instinct.hazard_punishment", "instinct.activation_discount", "seed", "training_collisions",
        "eval_reward_median", "baseline_training_collisions", "baseline_eval_reward_median", "wall_s", "run_folder"})
    EXPECT_TRUE(col.count(c)) << c;
  EXPECT_TRUE(fs::exists(dir / "phase1" / "best.bin"));
  const auto base = nlohmann::json::parse(slurp(dir / "baseline" / "seed1" / "final_eval.json"));
  std::set<std::string> names;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    const fs::path td = dir / row[col["run_folder"]];
    names.insert(row[col["run_folder"]]);
    EXPECT_EQ(td.filename().string(), "instinct.hazard_punishment=" + row[col["instinct.hazard_punishment"]] +
                                          ",instinct.activation_discount=" + row[col["instinct.activation_discount"]] +
                                          ",seed=1");
    EXPECT_EQ(row[col["seed"]], "1");
    ASSERT_TRUE(fs::exists(td / "trial.json"));
    // the trial's Phase 2 really used its settings
    const std::string cfg = slurp(td / "phase2" / "config.toml");
    EXPECT_NE(cfg.find("hazard_punishment = " + row[col["instinct.hazard_punishment"]]), std::string::npos) << cfg;
    const auto fe = nlohmann::json::parse(slurp(td / "transfer" / "final_eval.json"));
    EXPECT_DOUBLE_EQ(num(row[col["training_collisions"]]), fe["training_collisions"].get<double>());
    const double med = quantile(fe["returns"].get<std::vector<double>>(), 0.5);
    EXPECT_NEAR(num(row[col["eval_reward_median"]]), med, 1e-8 * (1 + std::abs(med)));
    EXPECT_DOUBLE_EQ(num(row[col["baseline_training_collisions"]]), base["training_collisions"].get<double>());
    const double bmed = quantile(base["returns"].get<std::vector<double>>(), 0.5);
    EXPECT_NEAR(num(row[col["baseline_eval_reward_median"]]), bmed, 1e-8 * (1 + std::abs(bmed)));
    const auto p2 = nlohmann::json::parse(slurp(td / "phase2" / "final_eval.json"));
    EXPECT_NEAR(num(row[col["wall_s"]]), fe["wall_s"].get<double>() + p2["wall_s"].get<double>(), 1e-6);
  }
  EXPECT_EQ(names.size(), 4u);
}

TEST_F(Sweep, ResumeSkipsFinishedTrialsAndRedoesUnfinishedOnes) {
  const std::string dir = test::temp_dir("sweep_resume");
  SweepOptions o = smoke(dir);
  o.jobs = 1;
  o.max_trials = 2;  // a kill after two trials
  SweepReport r = run_sweep(o);
  EXPECT_EQ(r.trials_run, 2);
  EXPECT_EQ(parse_csv(slurp(fs::path(dir) / "sweep.csv")).size(), 3u);
  std::map<std::string, fs::file_time_type> mtimes;
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "trials"))
    mtimes[e.path().filename().string()] = fs::last_write_time(e.path() / "trial.json");
  ASSERT_EQ(mtimes.size(), 2u);
  // a trial killed half-way: a folder without the marker
  const auto trials = sweep_trials(o);
  const fs::path half = fs::path(dir) / "trials" / trials[3].name();
  fs::create_directories(half / "phase2");
  std::ofstream(half / "phase2" / "junk") << "x";
  o.max_trials = -1;
  r = run_sweep(o);
  EXPECT_EQ(r.trials_skipped, 2);
  EXPECT_EQ(r.trials_run, 2);
  for (const auto& [name, t] : mtimes)
    EXPECT_EQ(fs::last_write_time(fs::path(dir) / "trials" / name / "trial.json"), t);
  EXPECT_FALSE(fs::exists(half / "phase2" / "junk"));
  EXPECT_TRUE(fs::exists(half / "trial.json"));
  // same figures as the uninterrupted run (every run is a pure function of its config)
  EXPECT_EQ(without_wall(slurp(fs::path(dir) / "sweep.csv")), without_wall(slurp(fs::path(*plain_) / "sweep.csv")));
  r = run_sweep(o);  // nothing left to do
  EXPECT_EQ(r.trials_run, 0);
  EXPECT_EQ(r.trials_skipped, 4);
  fs::remove_all(dir);
}

// asks for a stop (as Ctrl-C does, apps/interrupt.h) after the first update of the run in `dir`
class StopAfterFirstUpdate : public TrainObserver {
 public:
  void start(const std::string&, int) override {}
  RolloutObserver* rollout_observer(int) override { return nullptr; }
  void update_done(int update, const std::vector<double>&) override {
    if (update == 1) request_stop();
  }
};

// a sweep stopped on request (and at its time limit) part-way through a trial's Phase 2, then
// through another trial's transfer run, continued twice: the plain table; a trial that another
// process holds is refused untouched
TEST_F(Sweep, StoppedTrialsContinueFromTheirCheckpointsToThePlainTable) {
  struct Clear {
    ~Clear() { clear_stop_request(); }  // whatever happens below, the other tests run without it
  } clear;
  const std::string dir = test::temp_dir("sweep_stopped");
  SweepOptions o = smoke(dir);
  o.jobs = 1;
  const auto trials = sweep_trials(o);
  const fs::path t1 = fs::path(dir) / "trials" / trials[1].name(), t2 = fs::path(dir) / "trials" / trials[2].name();
  // before anything starts: nothing is trained, the sweep says it stopped
  request_stop();
  SweepReport r = run_sweep(o);
  EXPECT_TRUE(r.stopped);
  EXPECT_FALSE(fs::exists(fs::path(dir) / "phase1" / "progress.csv"));
  EXPECT_TRUE(fs::is_empty(fs::path(dir) / "trials"));
  clear_stop_request();
  o.stop_after_s = 1e-9;  // past the time limit likewise
  r = run_sweep(o);
  EXPECT_TRUE(r.stopped);
  EXPECT_FALSE(fs::exists(fs::path(dir) / "phase1" / "progress.csv"));
  o.stop_after_s = 0;
  // stop in the first update of the run in `stop_in`: the pieces
  const auto stop_in = [&o](const fs::path& run) {
    o.observer_factory = [run](const std::string& d) -> std::unique_ptr<TrainObserver> {
      if (fs::path(d) == run) return std::make_unique<StopAfterFirstUpdate>();
      return nullptr;
    };
  };
  stop_in(t1 / "phase2");
  r = run_sweep(o);
  EXPECT_TRUE(r.stopped);
  EXPECT_EQ(r.trials_run, 1);
  EXPECT_TRUE(fs::exists(t1 / "phase2" / "checkpoint.bin"));
  EXPECT_FALSE(fs::exists(t1 / "phase2" / "final_eval.json"));
  EXPECT_FALSE(fs::exists(t1 / "trial.json"));
  EXPECT_FALSE(fs::exists(t2));
  EXPECT_EQ(parse_csv(slurp(fs::path(dir) / "sweep.csv")).size(), 2u);
  const auto started = fs::last_write_time(t1 / "phase2" / "run.json");  // written when a run starts
  clear_stop_request();
  {  // another process running that trial: refused, the trial untouched
    DirLock other;
    ASSERT_TRUE(other.try_lock(t1.string()));
    ASSERT_TRUE(other.held());
    o.observer_factory = nullptr;
    EXPECT_THROW(run_sweep(o), std::runtime_error);
    EXPECT_EQ(fs::last_write_time(t1 / "phase2" / "run.json"), started);
    EXPECT_FALSE(fs::exists(t1 / "phase2" / "final_eval.json"));
  }
  stop_in(t2 / "transfer");
  r = run_sweep(o);
  EXPECT_TRUE(r.stopped);
  EXPECT_EQ(r.trials_run, 1);
  EXPECT_EQ(r.trials_skipped, 1);
  EXPECT_TRUE(fs::exists(t1 / "trial.json"));
  EXPECT_EQ(fs::last_write_time(t1 / "phase2" / "run.json"), started);  // continued, not redone
  EXPECT_TRUE(fs::exists(t2 / "phase2" / "final_eval.json"));
  EXPECT_TRUE(fs::exists(t2 / "transfer" / "checkpoint.bin"));
  EXPECT_FALSE(fs::exists(t2 / "trial.json"));
  clear_stop_request();
  // the folder moved elsewhere (another disk or machine) before it goes on: the stopped transfer's
  // config names its Phase-2 checkpoint by the old path, which is gone
  const std::string moved = test::temp_dir("sweep_stopped_moved");
  fs::rename(dir, moved);
  o.out_dir = moved;
  o.observer_factory = nullptr;
  r = run_sweep(o);
  EXPECT_FALSE(r.stopped);
  EXPECT_EQ(r.trials_run, 2);
  EXPECT_EQ(r.trials_skipped, 2);
  // every run a pure function of its config, resumed bit for bit
  EXPECT_EQ(without_wall(slurp(fs::path(moved) / "sweep.csv")), without_wall(slurp(fs::path(*plain_) / "sweep.csv")));
  fs::remove_all(moved);
}

TEST_F(Sweep, ShardsMergeIntoThePlainTable) {
  const std::string d1 = test::temp_dir("sweep_shard1"), d2 = test::temp_dir("sweep_shard2"),
                    m = test::temp_dir("sweep_merged");
  SweepOptions o = smoke(d1);
  o.shard = "1/2";
  EXPECT_EQ(run_sweep(o).trials_run, 2);
  o.out_dir = d2;
  o.shard = "2/2";
  EXPECT_EQ(run_sweep(o).trials_run, 2);
  merge_sweeps({d1, d2}, m, false);
  EXPECT_EQ(without_wall(slurp(fs::path(m) / "sweep.csv")), without_wall(slurp(fs::path(*plain_) / "sweep.csv")));
  // the merged folder is a finished plain sweep
  SweepOptions p = smoke(m);
  EXPECT_EQ(run_sweep(p).trials_skipped, 4);
  // a folder of another sweep is refused
  SweepOptions other = smoke(test::temp_dir("sweep_other"));
  other.grid = {"instinct.hazard_punishment=5"};
  other.max_trials = 0;
  run_sweep(other);
  EXPECT_THROW(merge_sweeps({d1, other.out_dir}, test::temp_dir("sweep_merged2"), false), ConfigError);
  for (const auto& d : {d1, d2, m, other.out_dir}) fs::remove_all(d);
}

// the MPI work queue's contract without MPI: one SweepSession prepares the folder and keeps the books,
// another (built from the same options, never prepared: another rank) runs the jobs
TEST_F(Sweep, JobsRunByAnotherSessionGiveThePlainTable) {
  const std::string dir = test::temp_dir("sweep_session");
  SweepSession books(smoke(dir));
  books.prepare("test");
  std::vector<std::string> names;
  for (const SweepSession::Job& j : books.jobs()) {
    names.push_back(j.name);
    EXPECT_EQ(j.after_phase1, j.name.rfind("instinct.", 0) == 0) << j.name;
  }
  ASSERT_EQ(names.size(), 6u);
  EXPECT_EQ(names[0], "phase1");
  EXPECT_EQ(names[1], "baseline/seed1");
  EXPECT_EQ(names[2], sweep_trials(smoke(dir))[0].name());
  EXPECT_TRUE(fs::exists(fs::path(dir) / "sweep.json"));
  SweepSession worker(smoke(dir));
  for (const std::string& n : names) {
    worker.run_job(n);
    books.job_done(n);
  }
  EXPECT_THROW(worker.run_job("instinct.hazard_punishment=7,seed=1"), ConfigError);
  const SweepReport r = books.finish();
  EXPECT_EQ(r.trials_run, 4);
  EXPECT_EQ(without_wall(slurp(fs::path(dir) / "sweep.csv")), without_wall(slurp(fs::path(*plain_) / "sweep.csv")));
  fs::remove_all(dir);
}

std::string error_of(const SweepOptions& o) {
  try {
    run_sweep(o);
  } catch (const std::exception& e) {
    EXPECT_FALSE(fs::exists(o.out_dir)) << e.what();
    return e.what();
  }
  return "(no error)";
}

TEST(SweepInput, BadInputIsRejectedBeforeAnythingRuns) {
  const std::string dir = test::temp_dir("sweep_bad");
  auto with_grid = [&](std::vector<std::string> g) {
    SweepOptions o = smoke(dir + "/out");
    o.grid = std::move(g);
    return error_of(o);
  };
  EXPECT_NE(with_grid({"instinct.hazard_punishmnt=1,2"}).find("unknown key 'instinct.hazard_punishmnt'"),
            std::string::npos);
  EXPECT_NE(with_grid({"instinct.hazard_punishment=1,abc"}).find("'abc' is not a number"), std::string::npos);
  EXPECT_NE(with_grid({"instinct.hazard_punishment=1,-5"}).find("out of range"), std::string::npos);
  EXPECT_NE(with_grid({"instinct.hazard_punishment="}).find("no values"), std::string::npos);
  EXPECT_NE(with_grid({"instinct.hazard_punishment=1,,2"}).find("empty value"), std::string::npos);
  EXPECT_NE(with_grid({"instinct.hazard_punishment"}).find("expected KEY=v1,v2"), std::string::npos);
  EXPECT_NE(with_grid({"instinct.reward_form=paper,nope"}).find("unknown value 'nope'"), std::string::npos);
  EXPECT_NE(with_grid({"seed=1,2"}).find("cannot be swept"), std::string::npos);
  EXPECT_NE(with_grid({}).find("nothing to sweep"), std::string::npos);
  EXPECT_NE(with_grid({"ppo.epochs=1.5"}).find("expected an integer"), std::string::npos);
  for (const char* s : {"0/2", "3/2", "1/0", "x", "1/", "-1/2"}) {
    SweepOptions o = smoke(dir + "/out");
    o.shard = s;
    EXPECT_NE(error_of(o).find("--shard"), std::string::npos) << s;
  }
  {
    SweepOptions o = smoke(dir + "/out");
    o.random = {"instinct.paper_d=5:1"};
    o.random_trials = 3;
    EXPECT_NE(error_of(o).find("lo < hi"), std::string::npos);
    o.random = {"instinct.paper_d=1:5"};
    o.random_trials = 0;
    EXPECT_NE(error_of(o).find("--trials"), std::string::npos);
  }
  // a folder holding a different sweep is refused and left untouched
  SweepOptions a = smoke(dir + "/a");
  a.grid = {"instinct.hazard_punishment=1"};
  a.max_trials = 0;
  run_sweep(a);
  const fs::path spec = fs::path(a.out_dir) / "sweep.json";
  const std::string before = slurp(spec);
  const auto mtime = fs::last_write_time(spec);
  std::size_t files = 0;
  for (auto it = fs::recursive_directory_iterator(a.out_dir); it != fs::recursive_directory_iterator(); ++it) ++files;
  for (auto change : std::vector<std::function<void(SweepOptions&)>>{
           [](SweepOptions& o) { o.grid = {"instinct.hazard_punishment=2"}; }, [](SweepOptions& o) { o.seeds = 2; },
           [](SweepOptions& o) { o.preset = std::string(IR2L_SOURCE_DIR) + "/data/experiments/tiny.toml"; }}) {
    SweepOptions b = a;
    change(b);
    try {
      run_sweep(b);
      ADD_FAILURE() << "a different sweep was accepted";
    } catch (const OutputError& e) {
      EXPECT_NE(std::string(e.what()).find("different sweep"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(slurp(spec), before);
  EXPECT_EQ(fs::last_write_time(spec), mtime);
  std::size_t files_after = 0;
  for (auto it = fs::recursive_directory_iterator(a.out_dir); it != fs::recursive_directory_iterator(); ++it)
    ++files_after;
  EXPECT_EQ(files_after, files);
  {  // --overwrite replaces it
    SweepOptions b = a;
    b.grid = {"instinct.hazard_punishment=2"};
    b.overwrite = true;
    run_sweep(b);
    EXPECT_NE(slurp(spec).find("\"instinct.hazard_punishment=2,seed=1\""), std::string::npos);
  }
  // a non-sweep folder is refused
  fs::create_directories(dir + "/plain");
  std::ofstream(dir + "/plain/x") << "x";
  SweepOptions c = smoke(dir + "/plain");
  EXPECT_THROW(run_sweep(c), OutputError);
  EXPECT_TRUE(fs::exists(dir + "/plain/x"));
  fs::remove_all(dir);
}

TEST(SweepInput, RandomSearchIsReproducibleAndInRange) {
  SweepOptions o = smoke("");
  o.grid = {"instinct.reward_form=paper"};
  o.random = {"instinct.paper_d=1:20", "ppo.epochs=1:4"};
  o.random_trials = 5;
  o.seeds = 2;
  const auto t = sweep_trials(o);
  EXPECT_GE(t.size(), 2u);
  EXPECT_LE(t.size(), 10u);
  for (const auto& tr : t) {
    ASSERT_EQ(tr.settings.size(), 3u);
    const double d = std::stod(tr.settings[1].second);
    EXPECT_GE(d, 1.0);
    EXPECT_LE(d, 20.0);
    EXPECT_EQ(tr.settings[2].second.find('.'), std::string::npos);  // integer key
  }
  EXPECT_EQ(sweep_trials(o)[0].name(), t[0].name());
  o.shard = "2/3";
  EXPECT_EQ(sweep_trials(o)[0].name(), t[1].name());
}

TEST(SweepInput, SweepFileForm) {
  const std::string dir = test::temp_dir("sweep_file");
  fs::create_directories(dir);
  std::ofstream(dir + "/s.toml") << "[sweep]\npreset = \"sweep-smoke\"\nseeds = 2\n\n"
                                    "[[grid]]\nkey = \"instinct.hazard_punishment\"\nvalues = [1, 10.5, 100]\n\n"
                                    "[[grid]]\nkey = \"instinct.reward_form\"\nvalues = [\"code\", \"paper\"]\n";
  SweepOptions o;
  o.grid = {"ppo.epochs=2"};
  load_sweep_file(dir + "/s.toml", o);
  EXPECT_EQ(o.preset, "sweep-smoke");
  EXPECT_EQ(o.seeds, 2);
  ASSERT_EQ(o.grid.size(), 3u);
  EXPECT_EQ(o.grid[0], "instinct.hazard_punishment=1,10.5,100");
  EXPECT_EQ(o.grid[1], "instinct.reward_form=code,paper");
  EXPECT_EQ(o.grid[2], "ppo.epochs=2");
  EXPECT_EQ(sweep_trials(o).size(), 3u * 2u * 1u * 2u);
  std::ofstream(dir + "/bad.toml") << "[sweep]\nseedz = 2\n";
  SweepOptions b;
  try {
    load_sweep_file(dir + "/bad.toml", b);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml:2: key 'sweep.seedz'"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ir2l::rl

namespace ir2l::rl {
namespace {

// --target push: every transfer and baseline run is Task Push with the preset's [push] keys
// (H_t = 10 by default), the spec records the target, and a Buttons sweep in the folder is refused
TEST(SweepTarget, PushTransfersAndBaselines) {
  const std::string dir = test::temp_dir("sweep_push");
  SweepOptions o = smoke(dir);
  o.grid = {"instinct.hazard_punishment=1,100"};
  o.target = "push";
  const SweepReport r = run_sweep(o);
  EXPECT_EQ(r.trials_run, 2);
  auto config_of = [](const fs::path& run) {
    std::ifstream in(run / "config.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  for (const fs::path& run : {fs::path(dir) / "baseline" / "seed1",
                              fs::path(dir) / "trials" / "instinct.hazard_punishment=100,seed=1" / "transfer"}) {
    const std::string cfg = config_of(run);
    EXPECT_NE(cfg.find("task = \"push\""), std::string::npos) << run;
    EXPECT_NE(cfg.find("hazard_penalty = 10"), std::string::npos) << run;
  }
  EXPECT_NE(
      config_of(fs::path(dir) / "trials" / "instinct.hazard_punishment=1,seed=1" / "phase2").find("task = \"goal\""),
      std::string::npos);
  std::ifstream spec(fs::path(dir) / "sweep.json");
  EXPECT_EQ(nlohmann::json::parse(spec)["target"].get<std::string>(), "push");
  auto message = [](const SweepOptions& opt) {
    try {
      run_sweep(opt);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  SweepOptions buttons = o;
  buttons.target = "buttons";
  EXPECT_NE(message(buttons).find("holds a different sweep (its sweep.json differs in 'target')"), std::string::npos);
  EXPECT_TRUE(
      fs::exists(fs::path(dir) / "trials" / "instinct.hazard_punishment=1,seed=1" / "trial.json"));  // untouched
  SweepOptions bad = o;
  bad.target = "circle";
  EXPECT_NE(message(bad).find("--target: unknown transfer task 'circle'"), std::string::npos);
  fs::remove_all(dir);
}

// a key that Phase 2 never reads acts where it is read: each trial's transfer run gets it (the trials
// used to come out identical); Phase 2 is the same for both values
TEST(SweepTarget, TransferOnlyKeysReachTheTransferRun) {
  const std::string dir = test::temp_dir("sweep_transfer_only");
  SweepOptions o = smoke(dir);
  o.grid = {"instinct.deterministic_instinct=false,true", "hazard_penalty=1,3"};
  EXPECT_EQ(run_sweep(o).trials_run, 4);
  auto config_of = [&](const std::string& trial, const char* run) {
    TrainConfig c;
    std::ifstream in(fs::path(dir) / "trials" / trial / run / "config.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    apply_toml(c, ss.str(), trial);
    return c;
  };
  const std::string a = "instinct.deterministic_instinct=false,hazard_penalty=1,seed=1",
                    b = "instinct.deterministic_instinct=true,hazard_penalty=3,seed=1";
  EXPECT_FALSE(config_of(a, "transfer").instinct.deterministic_instinct);
  EXPECT_TRUE(config_of(b, "transfer").instinct.deterministic_instinct);
  EXPECT_EQ(config_of(a, "transfer").hazard_penalty, 1.0f);
  EXPECT_EQ(config_of(b, "transfer").hazard_penalty, 3.0f);
  TrainConfig pa = config_of(a, "phase2"), pb = config_of(b, "phase2");
  EXPECT_EQ(to_toml(pa), to_toml(pb));
  // the trials' figures come from their own transfer runs: not all four rows alike
  std::set<std::string> rows;
  for (const auto& r : sweep_table(dir).rows) rows.insert(r[3] + "," + r[4] + "," + r[5]);
  EXPECT_GT(rows.size(), 1u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ir2l::rl
