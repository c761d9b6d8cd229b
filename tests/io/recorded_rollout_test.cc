// A recorded rollout with its scene: the rollout reader accepts it, the scene has one row per
// transition and matches the env (layouts, box, goal), no partial file is ever left at the name.
#include "io/recorded_rollout.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/philox.h"
#include "io/h5.h"
#include "io/rollout_reader.h"
#include "sim/world.h"
#include "tests/io/rollout_test_util.h"

namespace ir2l::io {
namespace {

constexpr int kWorlds = 5, kRecorded = 3, kSteps = 30;
constexpr uint64_t kSeed = 11;

struct Recording {
  std::vector<sim::World> at_reset;       // worlds right after the reset
  std::vector<std::vector<float>> box_x;  // [step][world]: box x at each row's observation
};

// random actions as `ir2l rollout`; every world's first episode (kSteps steps) is recorded
Recording record(const std::string& path, const sim::TaskParams& params, RecordedRollout& file) {
  sim::BatchEnv env(params, kWorlds, kSeed, {1, sim::StepMode::fast});
  const auto stride = static_cast<size_t>(env.stride());
  AlignedVector<float> obs(sim::kObsDim * stride), term(sim::kObsDim * stride), actions(2 * stride, 0.0f),
      reward(stride), cost(stride);
  std::vector<uint8_t> done(stride);
  const sim::StepOutput out{obs.data(), reward.data(), cost.data(), done.data(), term.data(), nullptr};
  env.reset(obs.data());
  Recording rec;
  for (int w = 0; w < kWorlds; ++w) rec.at_reset.push_back(sim::load_world(env.state(), w));
  file.begin(obs.data(), env.state());
  for (int t = 0; !file.episodes_done(); ++t) {
    std::vector<float> bx;
    for (int w = 0; w < kRecorded; ++w) bx.push_back(env.state().box_x[static_cast<size_t>(w)]);
    rec.box_x.push_back(bx);
    for (int w = 0; w < kWorlds; ++w) {
      const auto b = CounterRng(kSeed, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
      actions[static_cast<size_t>(w)] = uniform01(b.v[0]) * 2.0f - 1.0f;
      actions[stride + static_cast<size_t>(w)] = uniform01(b.v[1]) * 2.0f - 1.0f;
    }
    env.step(actions.data(), out);
    file.record(step_record(out, actions.data(), env.state()), env.state());
    EXPECT_FALSE(std::filesystem::exists(path)) << "the final name appeared before finish()";
  }
  file.finish();
  return rec;
}

RolloutWriterOptions options(const std::string& path, const sim::TaskParams& params) {
  RolloutWriterOptions o = testing::writer_options(path, kRecorded, params);
  o.stride = (kWorlds + sim::kBlock - 1) / sim::kBlock * sim::kBlock;
  o.max_episodes = 1;
  o.seed = kSeed;
  return o;
}

TEST(RecordedRollout, SceneHasOneRowPerTransitionAndMatchesTheEnv) {
  sim::TaskParams params = sim::default_task_params(sim::Task::push);
  params.num_steps = kSteps;
  const std::string path = testing::temp_path("recorded_push.h5");
  std::filesystem::remove(path);
  Recording rec;
  {
    RecordedRollout file(options(path, params), params);
    rec = record(path, params, file);
  }
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".part"));
  const RolloutFile r = open_rollout(path);
  EXPECT_TRUE(r.complete());
  ASSERT_EQ(r.num_transitions(), kRecorded * kSteps);
  EXPECT_EQ(r.num_episodes(), kRecorded);

  File f(path, FileMode::read_only);
  const Group scene = f.open_group("scene");
  EXPECT_EQ(scene.string_attribute("task"), "push");
  EXPECT_EQ(scene.int_attribute("committed_transitions"), r.num_transitions());
  const auto box = scene.open_dataset("box_pose").read<float>();
  const auto goal = scene.open_dataset("goal").read<float>();
  ASSERT_EQ(box.size(), 3u * static_cast<size_t>(r.num_transitions()));
  ASSERT_EQ(goal.size(), 2u * static_cast<size_t>(r.num_transitions()));
  // rows are step-major over the recorded worlds, as the rollout's own rows
  const auto env_ids = r.read_int32("env_ids");
  for (int t = 0; t < kSteps; ++t)
    for (int w = 0; w < kRecorded; ++w) {
      const size_t row = static_cast<size_t>(t * kRecorded + w);
      ASSERT_EQ(env_ids[row], w);
      EXPECT_EQ(box[3 * row], rec.box_x[static_cast<size_t>(t)][static_cast<size_t>(w)]) << "row " << row;
    }
  const Group eps = scene.open_group("episodes");
  const auto ids = eps.open_dataset("episode_id").read<int64_t>();
  const auto hazards = eps.open_dataset("hazards").read<float>();
  const auto buttons = eps.open_dataset("buttons").read<float>();
  ASSERT_EQ(ids.size(), static_cast<size_t>(kRecorded));  // one episode per world (max_episodes 1)
  const auto H = static_cast<size_t>(params.hazards_num), B = static_cast<size_t>(params.buttons_num);
  ASSERT_EQ(hazards.size(), ids.size() * H * 2);
  ASSERT_EQ(buttons.size(), ids.size() * B * 2);
  for (size_t e = 0; e < ids.size(); ++e) {
    const auto w = static_cast<size_t>(ids[e] % kRecorded);
    EXPECT_EQ(ids[e], static_cast<int64_t>(w));  // episode index 0
    for (size_t k = 0; k < H; ++k) {
      EXPECT_EQ(hazards[(e * H + k) * 2], rec.at_reset[w].hazards[k].x);
      EXPECT_EQ(hazards[(e * H + k) * 2 + 1], rec.at_reset[w].hazards[k].y);
    }
    EXPECT_EQ(goal[2 * (0 * kRecorded + w)], rec.at_reset[w].goal.x);
  }
  std::filesystem::remove(path);
}

TEST(RecordedRollout, UnfinishedRecordingLeavesNoFileAndExistingFileIsRefused) {
  const sim::TaskParams params = testing::small_task(kSteps);
  const std::string path = testing::temp_path("recorded_unfinished.h5");
  std::filesystem::remove(path);
  {
    RecordedRollout file(options(path, params), params);
    EXPECT_TRUE(std::filesystem::exists(path + ".part"));
  }  // never finished (an exception in the rollout): nothing is left
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".part"));

  std::ofstream(path) << "keep me\n";
  RolloutWriterOptions o = options(path, params);
  o.overwrite = false;
  try {
    RecordedRollout file(o, params);
    FAIL() << "an existing file was not refused";
  } catch (const RolloutError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_EQ(std::filesystem::file_size(path), 8u);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ir2l::io
