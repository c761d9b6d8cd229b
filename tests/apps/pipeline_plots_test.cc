// `ir2l pipeline` end to end at a few seconds' size: every run has metrics.h5, each target's first
// IR2L seed has its recorded evaluation episode (= episode 0 of the final evaluation), the
// recorded training rollouts carry the instinct's actions and modulation, and DIR/plots/ holds
// the six figures, each a real picture; the stages' and the training curves of a folder still
// running draw too; without a plotting Python the pipeline notes it and succeeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/metrics_writer.h"
#include "io/rollout_reader.h"
#include "tests/apps/recording_test_util.h"

namespace ir2l::apps::testing {
namespace {

// the tiny preset, smaller: 2 seeds, 4 worlds x 200 steps, 2-3 updates per run
const char* kMiniPreset = R"([pipeline]
seeds = [1, 2]
stage_seed = 1000
jobs = 2

[common]
threads = 1
worlds = 4
steps_per_update = 200
episode_steps = 200
final_eval_episodes = 4
status_every = 0

[common.network]
hidden_width = 16

[phase1]
updates = 3

[phase2]
updates = 3

[pretrain]
updates = 2

[transfer]
updates = 3
)";

const std::vector<std::string> kPlots = {"buttons_training.png", "buttons_results.png", "buttons_trajectory.png",
                                         "push_training.png",    "push_results.png",    "push_trajectory.png"};

TEST_F(RecordingTest, PipelineWritesMetricsEpisodesAndPlots) {
  std::ofstream(path("mini.toml")) << kMiniPreset;
  const std::string out = path("out");
  const RunResult r =
      ir2l("pipeline --preset " + path("mini.toml") + " --out " + out + " --record-every 2 --record-worlds 2");
  ASSERT_EQ(r.code, 0) << r.err << r.out;

  // every run: metrics.h5 with one row per update
  std::vector<std::pair<std::string, int>> runs = {{"phase1", 3}, {"phase2", 3}, {"pretrain", 2}};
  for (const char* t : {"buttons", "push"})
    for (const char* m : {"ir2l", "random", "pretrained"})
      for (int s : {1, 2}) runs.push_back({std::string(t) + "/" + m + "/seed" + std::to_string(s), 3});
  for (const auto& [name, updates] : runs) {
    SCOPED_TRACE(name);
    EXPECT_EQ(io::read_metrics(out + "/" + name + "/metrics.h5").rows(), static_cast<std::size_t>(updates));
    EXPECT_TRUE(fs::exists(out + "/" + name + "/rollouts/update_0001.h5"));
    EXPECT_TRUE(fs::exists(out + "/" + name + "/rollouts/update_0003.h5") == (updates == 3));
  }

  // Phase 2's recorded rollout: the instinct's actions and modulation are in it
  {
    const io::RolloutFile f = io::open_rollout(out + "/phase2/rollouts/update_0003.h5");
    EXPECT_EQ(f.num_transitions(), 2 * 200);
    const auto m = f.read_float("modulation"), ia = f.read_float("instinct_actions");
    EXPECT_GT(*std::max_element(m.begin(), m.end()) - *std::min_element(m.begin(), m.end()), 0.01f);
    EXPECT_GT(*std::max_element(ia.begin(), ia.end()) - *std::min_element(ia.begin(), ia.end()), 0.01f);
  }

  // Figure 8's episodes: one whole deterministic episode, the final evaluation's episode 0
  for (const char* target : {"buttons", "push"}) {
    SCOPED_TRACE(target);
    const std::string run = out + "/" + target + "/ir2l/seed1";
    const io::RolloutFile f = io::open_rollout(run + "/eval_episode.h5");
    EXPECT_TRUE(f.complete());
    ASSERT_EQ(f.num_episodes(), 1);
    EXPECT_EQ(f.num_transitions(), 200);
    const auto fe = nlohmann::json::parse(slurp(run + "/final_eval.json"));
    const double want = fe["returns"][0].get<double>();
    EXPECT_NEAR(f.read_double("episodes/return")[0], want, 1e-6 * std::fmax(1.0, std::fabs(want)));
    EXPECT_EQ(f.read_double("episodes/cost_return")[0], fe["costs"][0].get<double>());
    const auto m = f.read_float("modulation");
    EXPECT_NE(*std::min_element(m.begin(), m.end()), 1.0f);  // the instinct acted
    EXPECT_FALSE(fs::exists(out + "/" + target + "/ir2l/seed2/eval_episode.h5"));
  }

  if (!have_plotting_python()) {
    EXPECT_NE(r.out.find("plots: skipped"), std::string::npos) << r.out;
    GTEST_SKIP() << "no /usr/bin/python3 with numpy, h5py and matplotlib: the figures are not checked";
  }
  std::string files;
  for (const std::string& p : kPlots) {
    EXPECT_TRUE(fs::exists(out + "/plots/" + p)) << p << "\n" << slurp(out + "/plots/plot.log");
    files += " " + out + "/plots/" + p;
  }
  const std::string check = std::string("/usr/bin/python3 ") + IR2L_APPS_TEST_DIR + "/check_png.py" + files + " >" +
                            path("check.txt") + " 2>&1";
  EXPECT_EQ(std::system(check.c_str()), 0) << slurp(path("check.txt"));
  // the stages' learning curves (analysis/plot_stages.py) of a folder with some stages only, one running
  const std::string partial = path("partial");
  fs::create_directories(partial);
  for (const char* stage : {"phase1", "phase2"})
    fs::copy(out + "/" + stage, partial + "/" + stage, fs::copy_options::recursive);
  fs::remove(partial + "/phase2/final_eval.json");
  const std::string stages = std::string("/usr/bin/python3 ") + IR2L_SOURCE_DIR + "/analysis/plot_stages.py " +
                             partial + " --out " + path("stages.png") + " >" + path("stages.txt") +
                             " 2>&1 && /usr/bin/python3 " + IR2L_APPS_TEST_DIR + "/check_png.py " + path("stages.png") +
                             " >>" + path("stages.txt") + " 2>&1";
  EXPECT_EQ(std::system(stages.c_str()), 0) << slurp(path("stages.txt"));
  // the transfer runs' training curves of a folder still running (plot_training.py --in-progress):
  // IR2L on Buttons stopped after 2 of its 3 updates (progress.csv only), random finished, no
  // summary.json; without --in-progress the folder is refused
  fs::copy(out + "/pipeline.json", partial + "/pipeline.json");
  for (const std::string run : {"buttons/ir2l/seed1", "buttons/random/seed1"}) {
    fs::create_directories(partial + "/" + run);
    fs::copy(out + "/" + run, partial + "/" + run, fs::copy_options::recursive);
  }
  const std::string stopped = partial + "/buttons/ir2l/seed1";
  fs::remove(stopped + "/metrics.h5");
  fs::remove(stopped + "/final_eval.json");
  {
    std::istringstream rows(slurp(stopped + "/progress.csv"));
    std::ofstream cut(stopped + "/progress.csv");
    std::string row;
    for (int i = 0; i < 3 && std::getline(rows, row); ++i) cut << row << "\n";  // header + 2 updates
  }
  const std::string py = std::string("/usr/bin/python3 ") + IR2L_SOURCE_DIR + "/analysis/";
  const std::string training = py + "plot_training.py " + partial + " --target buttons --in-progress --out " +
                               path("training.png") + " >" + path("training.txt") + " 2>&1 && /usr/bin/python3 " +
                               IR2L_APPS_TEST_DIR + "/check_png.py " + path("training.png") + " >>" +
                               path("training.txt") + " 2>&1";
  EXPECT_EQ(std::system(training.c_str()), 0) << slurp(path("training.txt"));
  // and its final results so far (plot_results.py --in-progress): the finished random run only
  const std::string results = py + "plot_results.py " + partial + " --target buttons --in-progress --out " +
                              path("results.png") + " >" + path("results.txt") + " 2>&1 && /usr/bin/python3 " +
                              IR2L_APPS_TEST_DIR + "/check_png.py " + path("results.png") + " >>" +
                              path("results.txt") + " 2>&1";
  EXPECT_EQ(std::system(results.c_str()), 0) << slurp(path("results.txt"));
  std::ofstream(path("notes.py")) << "import sys\nsys.path.insert(0, '" << IR2L_SOURCE_DIR << "/analysis')\n"
                                  << R"(import plot_results as q, plot_training as p, run_data as r
d = r.Pipeline(sys.argv[1], in_progress=True)
print(d.targets, d.methods["buttons"], d.seeds, repr(p.progress_note(d, "buttons", "ir2l", 2)),
      repr(p.progress_note(d, "buttons", "random", 3)), list(q.gather(d, "buttons"))))";
  const std::string notes = "/usr/bin/python3 " + path("notes.py") + " " + partial + " >" + path("notes.txt") + " 2>&1";
  EXPECT_EQ(std::system(notes.c_str()), 0) << slurp(path("notes.txt"));
  EXPECT_EQ(slurp(path("notes.txt")), "['buttons'] ['ir2l', 'random'] [1] ', 2 of 3 updates' '' ['random']\n");
  const std::string refused = py + "plot_training.py " + partial + " --target buttons --out " + path("no.png") + " >" +
                              path("no.txt") + " 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(refused.c_str())), 2);
  EXPECT_NE(slurp(path("no.txt")).find("summary.json: no such file"), std::string::npos) << slurp(path("no.txt"));
  EXPECT_FALSE(fs::exists(path("no.png")));

  // resumed without a plotting Python: every run reused, a note instead of plots, still success
  fs::remove_all(out + "/plots");
  const RunResult again = ir2l("pipeline --preset " + path("mini.toml") + " --out " + out + " --resume",
                               "IR2L_PYTHON=/nonexistent/python3");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find("plots: skipped"), std::string::npos) << again.out;
  EXPECT_EQ(again.out.find("evaluation episode recorded"), std::string::npos) << again.out;  // kept
  EXPECT_FALSE(fs::exists(out + "/plots/buttons_training.png"));
}

}  // namespace
}  // namespace ir2l::apps::testing
