// `ir2l rollout --checkpoint`: the agent of a training checkpoint acts, its actions and modulation
// are recorded; with an instinct the executed action is m·a_P + (1 − m)·a_I, row by row.
// `--record-worlds W` writes worlds 0..W-1 only, row for row as a full recording. `--scene` adds
// the group `scene` without changing the rollout's own datasets.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "io/rollout_reader.h"
#include "tests/apps/recording_test_util.h"

namespace {

namespace fs = std::filesystem;

class RolloutCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ir2l_rollout_ckpt_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  int ir2l(const std::string& args, std::string* err = nullptr) const {
    const std::string e = path("stderr.txt");
    const int status = std::system((std::string(IR2L_BINARY) + " " + args + " >/dev/null 2>" + e).c_str());
    if (err) {
      std::ifstream in(e);
      std::stringstream ss;
      ss << in.rdbuf();
      *err = ss.str();
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  fs::path dir_;
};

constexpr const char* kTiny =
    "--set worlds=2 --set steps_per_update=100 --set episode_steps=100 --set network.hidden_width=8 "
    "--set final_eval_episodes=1 --set status_every=0 --set updates=1";

TEST_F(RolloutCheckpoint, InstinctActionsAndModulationAreRecorded) {
  std::string err;
  ASSERT_EQ(ir2l(std::string("train --out ") + path("p1") + " " + kTiny, &err), 0) << err;
  ASSERT_EQ(ir2l(std::string("train --out ") + path("p2") + " " + kTiny +
                     " --set phase=instinct --set policy_checkpoint=" + path("p1/checkpoint.bin"),
                 &err),
            0)
      << err;
  // the checkpoint's own task (Task Goal, 100-step episodes) unless --task names another
  ASSERT_EQ(ir2l("rollout --checkpoint " + path("p2/checkpoint.bin") + " --worlds 5 --episodes 1 --threads 1 --out " +
                     path("r.h5"),
                 &err),
            0)
      << err;
  const ir2l::io::RolloutFile f = ir2l::io::open_rollout(path("r.h5"));
  ASSERT_EQ(f.num_transitions(), 5 * 100);
  const auto cfg = nlohmann::json::parse(f.config());
  EXPECT_EQ(cfg["policy"].get<std::string>(), "checkpoint");
  EXPECT_EQ(cfg["agent"].get<std::string>(), "policy + instinct");
  const auto a = f.read_float("actions"), ap = f.read_float("policy_actions"), ai = f.read_float("instinct_actions"),
             m = f.read_float("modulation");
  ASSERT_EQ(a.size(), 2 * m.size());
  int not_one = 0;
  for (std::size_t r = 0; r < m.size(); ++r) {
    not_one += m[r] != 1.0f;
    for (std::size_t k = 0; k < 2; ++k) {
      const float want = m[r] * ap[2 * r + k] + (1.0f - m[r]) * ai[2 * r + k];
      EXPECT_NEAR(a[2 * r + k], want, 1e-6f) << "row " << r;
    }
  }
  EXPECT_GT(not_one, 0);  // an untrained instinct does not output m = 1 exactly
  // the policy mean is deterministic: the same command gives the same file contents
  ASSERT_EQ(ir2l("rollout --checkpoint " + path("p2/checkpoint.bin") + " --worlds 5 --episodes 1 --threads 1 --out " +
                     path("r2.h5"),
                 &err),
            0)
      << err;
  EXPECT_EQ(ir2l::io::open_rollout(path("r2.h5")).read_float("actions"), a);
}

TEST_F(RolloutCheckpoint, PolicyOnlySampledDiffersFromMean) {
  std::string err;
  ASSERT_EQ(ir2l(std::string("train --out ") + path("p1") + " " + kTiny, &err), 0) << err;
  const std::string base =
      "rollout --checkpoint " + path("p1/checkpoint.bin") + " --task buttons --worlds 3 --steps 20 --threads 1 --out ";
  ASSERT_EQ(ir2l(base + path("mean.h5"), &err), 0) << err;
  ASSERT_EQ(ir2l(base + path("sampled.h5") + " --sample", &err), 0) << err;
  const ir2l::io::RolloutFile mean = ir2l::io::open_rollout(path("mean.h5")),
                              sampled = ir2l::io::open_rollout(path("sampled.h5"));
  EXPECT_EQ(nlohmann::json::parse(mean.config())["task"].get<std::string>(), "buttons");
  EXPECT_EQ(mean.read_float("modulation"), std::vector<float>(60, 1.0f));
  EXPECT_EQ(mean.read_float("instinct_actions"), std::vector<float>(120, 0.0f));
  EXPECT_EQ(mean.read_float("actions"), mean.read_float("policy_actions"));
  EXPECT_NE(mean.read_float("actions"), sampled.read_float("actions"));
}

TEST_F(RolloutCheckpoint, RecordWorldsKeepsTheFirstWorldsOnly) {
  // every world steps, only worlds 0..2 are written: their rows equal those of a full recording
  std::string err;
  const std::string base = "rollout --task buttons --worlds 20 --steps 30 --threads 1 --seed 4 --out ";
  ASSERT_EQ(ir2l(base + path("all.h5"), &err), 0) << err;
  ASSERT_EQ(ir2l(base + path("sub.h5") + " --record-worlds 3", &err), 0) << err;
  const ir2l::io::RolloutFile all = ir2l::io::open_rollout(path("all.h5"));
  const ir2l::io::RolloutFile sub = ir2l::io::open_rollout(path("sub.h5"));
  ASSERT_EQ(all.num_transitions(), 20 * 30);
  ASSERT_EQ(sub.num_transitions(), 3 * 30);
  EXPECT_EQ(nlohmann::json::parse(sub.config())["record_worlds"].get<int>(), 3);
  const auto ids_all = all.read_int32("env_ids"), ids_sub = sub.read_int32("env_ids");
  const auto obs_all = all.read_float("observations"), obs_sub = sub.read_float("observations");
  const auto act_all = all.read_float("actions"), act_sub = sub.read_float("actions");
  std::vector<std::size_t> kept;
  for (std::size_t r = 0; r < ids_all.size(); ++r)
    if (ids_all[r] < 3) kept.push_back(r);
  ASSERT_EQ(kept.size(), ids_sub.size());
  for (std::size_t r = 0; r < kept.size(); ++r) {
    ASSERT_EQ(ids_sub[r], ids_all[kept[r]]) << "row " << r;
    for (std::size_t f = 0; f < 92; ++f) ASSERT_EQ(obs_sub[92 * r + f], obs_all[92 * kept[r] + f]) << r << "," << f;
    for (std::size_t k = 0; k < 2; ++k) ASSERT_EQ(act_sub[2 * r + k], act_all[2 * kept[r] + k]) << r;
  }
  // out of range, or without --out: one line naming the option, exit 2, no file
  EXPECT_EQ(ir2l(base + path("bad.h5") + " --record-worlds 21", &err), 2);
  EXPECT_NE(err.find("--record-worlds must be in [0, --worlds = 20]"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(path("bad.h5")));
  EXPECT_EQ(ir2l("rollout --worlds 4 --steps 2 --record-worlds 2", &err), 2);
  EXPECT_NE(err.find("--record-worlds needs --out"), std::string::npos) << err;
}

TEST_F(RolloutCheckpoint, SceneIsAddedWithoutChangingTheRollout) {
  std::string err;
  // Task Push (box and goal), 1100 steps: one finished and one unfinished episode per recorded world
  const std::string base = "rollout --task push --worlds 6 --steps 1100 --threads 1 --seed 3 --record-worlds 4 --out ";
  ASSERT_EQ(ir2l(base + path("plain.h5"), &err), 0) << err;
  ASSERT_EQ(ir2l(base + path("scene.h5") + " --scene", &err), 0) << err;
  EXPECT_FALSE(fs::exists(path("scene.h5.part")));
  const ir2l::io::RolloutFile plain = ir2l::io::open_rollout(path("plain.h5"));
  const ir2l::io::RolloutFile scene = ir2l::io::open_rollout(path("scene.h5"));
  ASSERT_TRUE(scene.complete());
  const auto T = static_cast<uint64_t>(4 * 1100);
  ASSERT_EQ(scene.num_transitions(), static_cast<int64_t>(T));
  for (const char* name : {"observations", "next_observations", "actions", "rewards", "costs"})
    EXPECT_EQ(scene.read_float(name), plain.read_float(name)) << name;
  EXPECT_EQ(scene.read_int64("episode_ids"), plain.read_int64("episode_ids"));
  EXPECT_TRUE(nlohmann::json::parse(scene.config())["scene"].get<bool>());
  EXPECT_EQ(scene.shape("scene/box_pose"), (std::vector<uint64_t>{T, 3}));
  EXPECT_EQ(scene.shape("scene/goal"), (std::vector<uint64_t>{T, 2}));
  // every episode with recorded rows (4 finished, 4 unfinished), each with its hazards
  const auto ids = scene.read_int64("episode_ids");
  std::vector<int64_t> distinct(ids.begin(), ids.end());
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  auto scene_ids = scene.read_int64("scene/episodes/episode_id");
  std::sort(scene_ids.begin(), scene_ids.end());
  EXPECT_EQ(scene_ids, distinct);
  EXPECT_EQ(scene_ids.size(), 8u);
  const auto hazards = scene.shape("scene/episodes/hazards");
  ASSERT_EQ(hazards.size(), 3u);
  EXPECT_EQ(hazards[0], 8u);
  for (float v : scene.read_float("scene/box_pose")) ASSERT_TRUE(std::isfinite(v));
  if (ir2l::apps::testing::have_plotting_python()) {
    const std::string cmd = "/usr/bin/python3 " + std::string(IR2L_SOURCE_DIR) + "/analysis/plot_trajectory.py " +
                            path("scene.h5") + " --out " + path("t.png") + " >/dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    EXPECT_GT(fs::file_size(path("t.png")), 10000u);
  }
  // an existing file is not clobbered (and no .part is left); --scene alone is a usage error
  const auto before = fs::file_size(path("scene.h5"));
  EXPECT_EQ(ir2l(base + path("scene.h5") + " --scene", &err), 2);
  EXPECT_NE(err.find("exists"), std::string::npos) << err;
  EXPECT_EQ(fs::file_size(path("scene.h5")), before);
  EXPECT_FALSE(fs::exists(path("scene.h5.part")));
  EXPECT_EQ(ir2l("rollout --worlds 4 --steps 2 --scene", &err), 2);
  EXPECT_NE(err.find("--scene needs --out"), std::string::npos) << err;
}

TEST_F(RolloutCheckpoint, BadCheckpointIsOneLineAndNoFile) {
  std::ofstream(path("bad.bin")) << "not a checkpoint";
  std::string err;
  EXPECT_EQ(ir2l("rollout --checkpoint " + path("bad.bin") + " --worlds 2 --steps 2 --out " + path("r.h5"), &err), 2);
  EXPECT_NE(err.find("bad.bin"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(path("r.h5")));
  EXPECT_EQ(ir2l("rollout --sample --worlds 2 --steps 2", &err), 2);
  EXPECT_NE(err.find("--sample needs --checkpoint"), std::string::npos) << err;
}

}  // namespace
