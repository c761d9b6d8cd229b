// `ir2l train` records metrics.h5 (equal to progress.csv, kept consistent on resume) and, with
// --record-every, rollout files the rollout reader accepts; recording changes no result.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>

#include "io/metrics_writer.h"
#include "io/rollout_reader.h"
#include "tests/apps/recording_test_util.h"

namespace ir2l::apps::testing {
namespace {

void expect_metrics_equal_progress(const std::string& run_dir) {
  SCOPED_TRACE(run_dir);
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  RecordingTest::read_csv(run_dir + "/progress.csv", header, rows);
  const io::MetricsTable t = io::read_metrics(run_dir + "/metrics.h5");
  ASSERT_EQ(t.columns, header);
  ASSERT_EQ(t.rows(), rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < header.size(); ++c) {
      const double h5 = t.values[r * header.size() + c], csv = rows[r][c];
      // progress.csv carries 8 significant digits
      if (std::isnan(csv))
        EXPECT_TRUE(std::isnan(h5)) << header[c] << " row " << r;
      else
        EXPECT_LE(std::fabs(h5 - csv), 1e-7 * std::fmax(1.0, std::fabs(csv))) << header[c] << " row " << r;
    }
}

TEST_F(RecordingTest, MetricsAgreeWithProgressCsv) {
  const RunResult r = ir2l("train --out " + path("run") + " " + kQuickRun + " --set updates=3");
  ASSERT_EQ(r.code, 0) << r.err;
  expect_metrics_equal_progress(path("run"));
  EXPECT_EQ(io::read_metrics(path("run/metrics.h5")).column("Train/Epoch"), (std::vector<double>{1, 2, 3}));
  EXPECT_FALSE(fs::exists(path("run/rollouts")));  // no --record-every: no rollout files
}

TEST_F(RecordingTest, RecordEveryWritesRolloutsTheReaderAccepts) {
  const RunResult r =
      ir2l("train --out " + path("run") + " " + kQuickRun + " --set updates=4 --record-every 2 --record-worlds 3");
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(path("run/rollouts"))) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"update_0001.h5", "update_0003.h5"}));
  for (const std::string& name : files) {
    SCOPED_TRACE(name);
    const io::RolloutFile f = io::open_rollout(path("run/rollouts/" + name));
    EXPECT_TRUE(f.complete());
    EXPECT_EQ(f.num_transitions(), 3 * 200);  // 3 recorded worlds x 200 steps
    EXPECT_EQ(f.num_episodes(), 3);           // 200-step episodes
    const auto cfg = nlohmann::json::parse(f.config());
    EXPECT_EQ(cfg["update"].get<int>(), name == "update_0001.h5" ? 1 : 3);
    EXPECT_EQ(cfg["recorded_worlds"].get<int>(), 3);
    const auto actions = f.read_float("actions"), policy = f.read_float("policy_actions");
    const auto modulation = f.read_float("modulation"), instinct = f.read_float("instinct_actions");
    ASSERT_EQ(actions.size(), policy.size());
    int differ = 0;
    for (std::size_t i = 0; i < actions.size(); ++i) {
      ASSERT_LE(std::fabs(actions[i]), 1.0f);  // as executed: clipped
      EXPECT_EQ(actions[i], std::fmax(-1.0f, std::fmin(1.0f, policy[i])));
      differ += actions[i] != policy[i];
      EXPECT_EQ(instinct[i], 0.0f);
    }
    EXPECT_LT(differ, static_cast<int>(actions.size()));  // the sampled actions, not a constant
    for (float m : modulation) EXPECT_EQ(m, 1.0f);        // no instinct
    const auto scene_box = f.shape("scene/box_pose");
    ASSERT_EQ(scene_box.size(), 2u);
    EXPECT_EQ(scene_box[0], static_cast<uint64_t>(f.num_transitions()));
  }
  expect_metrics_equal_progress(path("run"));
  if (have_plotting_python()) {  // the analysis scripts read it too
    const std::string a = std::string(IR2L_SOURCE_DIR) + "/analysis/";
    EXPECT_EQ(
        std::system(("/usr/bin/python3 " + a + "load_rollout.py " + path("run/rollouts/update_0003.h5") + " >/dev/null")
                        .c_str()),
        0);
    EXPECT_EQ(std::system(("/usr/bin/python3 " + a + "plot_trajectory.py " + path("run/rollouts/update_0003.h5") +
                           " --out " + path("t.png") + " >/dev/null")
                              .c_str()),
              0);
    EXPECT_TRUE(fs::exists(path("t.png")));
  }
}

// progress.csv without its timing columns, and the final evaluation
std::string results_of(const std::string& run_dir) {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  RecordingTest::read_csv(run_dir + "/progress.csv", header, rows);
  std::ostringstream s;
  s.precision(17);
  for (const auto& row : rows)
    for (std::size_t c = 0; c < header.size(); ++c)
      if (header[c].rfind("Time/", 0) != 0) s << header[c] << "=" << row[c] << " ";
  const auto fe = nlohmann::json::parse(RecordingTest::slurp(run_dir + "/final_eval.json"));
  s << fe["returns"].dump() << fe["costs"].dump() << fe["training_collisions"].dump();
  return s.str();
}

TEST_F(RecordingTest, RecordingDoesNotChangeTheRun) {
  const std::string common = std::string(kQuickRun) + " --set updates=3 --set hazard_penalty=1";
  ASSERT_EQ(ir2l("train --out " + path("plain") + " " + common).code, 0);
  const RunResult r = ir2l("train --out " + path("recorded") + " " + common + " --record-every 1");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(path("recorded/rollouts/update_0003.h5")));
  EXPECT_EQ(results_of(path("plain")), results_of(path("recorded")));
}

TEST_F(RecordingTest, ResumeKeepsMetricsConsistentWithProgress) {
  const std::string run = path("run");
  ASSERT_EQ(ir2l("train --out " + run + " " + kQuickRun + " --set updates=2").code, 0);
  RunResult r = ir2l("train --resume --out " + run + " " + kQuickRun + " --set updates=4");
  ASSERT_EQ(r.code, 0) << r.err;
  expect_metrics_equal_progress(run);
  EXPECT_EQ(io::read_metrics(run + "/metrics.h5").rows(), 4u);
  // a run folder of an older build (no metrics.h5): rebuilt from progress.csv on resume
  fs::remove(run + "/metrics.h5");
  r = ir2l("train --resume --out " + run + " " + kQuickRun + " --set updates=5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("metrics.h5 rebuilt from progress.csv (4 rows)"), std::string::npos) << r.out;
  expect_metrics_equal_progress(run);
  EXPECT_EQ(io::read_metrics(run + "/metrics.h5").rows(), 5u);
  // --overwrite starts over: no rows or rollouts of the earlier run survive
  ASSERT_EQ(ir2l("train --overwrite --out " + run + " " + kQuickRun + " --set updates=1 --record-every 1").code, 0);
  EXPECT_EQ(io::read_metrics(run + "/metrics.h5").rows(), 1u);
  ASSERT_EQ(ir2l("train --overwrite --out " + run + " " + kQuickRun + " --set updates=1").code, 0);
  EXPECT_FALSE(fs::exists(run + "/rollouts"));
}

// a folder started by a build without the goal columns goes on without them, in progress.csv and
// metrics.h5, and computes what a run of this build does
TEST_F(RecordingTest, AnOlderBuildsRunGoesOnInItsOwnColumns) {
  const std::string old = path("old"), whole = path("whole");
  ASSERT_EQ(ir2l("train --out " + whole + " " + kQuickRun + " --set updates=3").code, 0);
  ASSERT_EQ(ir2l("train --out " + old + " " + kQuickRun + " --set updates=2").code, 0);
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  RecordingTest::read_csv(old + "/progress.csv", header, rows);
  std::vector<std::size_t> keep;
  for (std::size_t c = 0; c < header.size(); ++c)
    if (header[c] != "Metrics/TrainGoals" && header[c] != "Metrics/EvalGoals") keep.push_back(c);
  ASSERT_EQ(keep.size() + 2, header.size());
  {  // as an older build wrote it (its metrics.h5 stays: it no longer matches, so it is rebuilt)
    std::ifstream in(old + "/progress.csv");
    std::string text, line;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      for (std::size_t i = 0; i < keep.size(); ++i) text += (i ? "," : "") + cells[keep[i]];
      text += "\n";
    }
    std::ofstream(old + "/progress.csv") << text;
  }
  const RunResult r = ir2l("train --resume --out " + old + " " + kQuickRun + " --set updates=3");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("metrics.h5 rebuilt from progress.csv (2 rows)"), std::string::npos) << r.out;
  expect_metrics_equal_progress(old);
  std::vector<std::string> h_old, h_whole;
  std::vector<std::vector<double>> r_old, r_whole;
  RecordingTest::read_csv(old + "/progress.csv", h_old, r_old);
  RecordingTest::read_csv(whole + "/progress.csv", h_whole, r_whole);
  ASSERT_EQ(h_old.size(), keep.size());
  ASSERT_EQ(r_old.size(), 3u);
  for (std::size_t i = 0; i < keep.size(); ++i) {
    ASSERT_EQ(h_old[i], h_whole[keep[i]]);
    if (h_old[i].rfind("Time/", 0) == 0) continue;
    for (std::size_t u = 0; u < 3; ++u) EXPECT_EQ(r_old[u][i], r_whole[u][keep[i]]) << h_old[i] << " update " << u + 1;
  }
}

TEST_F(RecordingTest, BadRecordOptionsAreOneLineErrorsBeforeAnyOutput) {
  for (const std::string& bad :
       {std::string("--record-every -1"), std::string("--record-worlds 9"), std::string("--record-worlds -2")}) {
    SCOPED_TRACE(bad);
    const RunResult r = ir2l("train --out " + path("run") + " " + kQuickRun + " " + bad);
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(bad.substr(0, bad.find(' '))), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("run")));
  }
}

}  // namespace
}  // namespace ir2l::apps::testing
