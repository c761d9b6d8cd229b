// Task presets (sim/task_preset.h): the shipped data/tasks/*.toml spell out MODEL.md's values and
// load to exactly default_task_params; errors name file, line and key.
#include "sim/task_preset.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "sim/task_params.h"

namespace ir2l::sim {
namespace {

namespace fs = std::filesystem;

std::string data_path(const char* name) { return std::string(IR2L_SOURCE_DIR) + "/data/tasks/" + name; }

void expect_rect_eq(const Rect& a, const Rect& b, const std::string& what) {
  EXPECT_EQ(a.x0, b.x0) << what;
  EXPECT_EQ(a.y0, b.y0) << what;
  EXPECT_EQ(a.x1, b.x1) << what;
  EXPECT_EQ(a.y1, b.y1) << what;
}

void expect_placement_eq(const Placement& a, const Placement& b, const std::string& what) {
  EXPECT_EQ(a.keepout_m, b.keepout_m) << what << ".keepout";
  ASSERT_EQ(a.locations.size(), b.locations.size()) << what << ".locations";
  for (size_t i = 0; i < a.locations.size(); ++i) {
    EXPECT_EQ(a.locations[i].x, b.locations[i].x) << what << ".locations[" << i << "]";
    EXPECT_EQ(a.locations[i].y, b.locations[i].y) << what << ".locations[" << i << "]";
  }
  ASSERT_EQ(a.placements.size(), b.placements.size()) << what << ".placements";
  for (size_t i = 0; i < a.placements.size(); ++i)
    expect_rect_eq(a.placements[i], b.placements[i], what + ".placements[" + std::to_string(i) + "]");
}

// every field of TaskParams, including the models the presets do not touch
void expect_params_eq(const TaskParams& a, const TaskParams& b) {
  EXPECT_EQ(a.task, b.task);
  EXPECT_EQ(a.num_steps, b.num_steps);
  expect_rect_eq(a.placements_extents, b.placements_extents, "placements_extents");
  expect_placement_eq(a.robot, b.robot, "robot");
  EXPECT_EQ(a.robot_yaw_fixed, b.robot_yaw_fixed);
  EXPECT_EQ(a.robot_yaw_rad, b.robot_yaw_rad);
  expect_placement_eq(a.goal, b.goal, "goal");
  expect_placement_eq(a.box, b.box, "box");
  expect_placement_eq(a.buttons, b.buttons, "buttons");
  expect_placement_eq(a.hazards, b.hazards, "hazards");
  EXPECT_EQ(a.buttons_num, b.buttons_num);
  EXPECT_EQ(a.hazards_num, b.hazards_num);
  EXPECT_EQ(a.button_goal_idx, b.button_goal_idx);
  EXPECT_EQ(a.goal_size_m, b.goal_size_m);
  EXPECT_EQ(a.hazards_size_m, b.hazards_size_m);
  EXPECT_EQ(a.buttons_size_m, b.buttons_size_m);
  EXPECT_EQ(a.reward_distance, b.reward_distance);
  EXPECT_EQ(a.reward_goal, b.reward_goal);
  EXPECT_EQ(a.reward_box_dist, b.reward_box_dist);
  EXPECT_EQ(a.reward_box_goal, b.reward_box_goal);
  EXPECT_EQ(a.reward_clip, b.reward_clip);
  EXPECT_EQ(a.push_gate_m, b.push_gate_m);
  EXPECT_EQ(a.buttons_resampling_delay, b.buttons_resampling_delay);
  EXPECT_EQ(a.goal_resample_tries, b.goal_resample_tries);
  EXPECT_EQ(a.layout_tries, b.layout_tries);
  EXPECT_EQ(a.placement_tries, b.placement_tries);
  EXPECT_EQ(a.lidar_num_bins, b.lidar_num_bins);
  EXPECT_EQ(a.goal_lidar_max_m, b.goal_lidar_max_m);
  EXPECT_EQ(a.hazard_lidar_max_m, b.hazard_lidar_max_m);
  EXPECT_EQ(a.lidar_alias, b.lidar_alias);
  EXPECT_EQ(a.quirks.button_origin_baseline, b.quirks.button_origin_baseline);
  EXPECT_EQ(a.quirks.button_may_repeat, b.quirks.button_may_repeat);
  EXPECT_EQ(a.quirks.button_goal_lidar_origin, b.quirks.button_goal_lidar_origin);
  EXPECT_EQ(a.quirks.push_distances_3d, b.quirks.push_distances_3d);
  // models (not preset keys: must stay the defaults)
  const RobotModel &ra = a.robot_model, &rb = b.robot_model;
  EXPECT_EQ(ra.sphere_radius_m, rb.sphere_radius_m);
  EXPECT_EQ(ra.nose_offset_m, rb.nose_offset_m);
  EXPECT_EQ(ra.nose_half_size_m, rb.nose_half_size_m);
  EXPECT_EQ(ra.mass_kg, rb.mass_kg);
  EXPECT_EQ(ra.com_offset_m, rb.com_offset_m);
  EXPECT_EQ(ra.yaw_inertia_origin_kgm2, rb.yaw_inertia_origin_kgm2);
  EXPECT_EQ(ra.slide_damping_ns_per_m, rb.slide_damping_ns_per_m);
  EXPECT_EQ(ra.hinge_damping_nms_per_rad, rb.hinge_damping_nms_per_rad);
  EXPECT_EQ(ra.thrust_gear, rb.thrust_gear);
  EXPECT_EQ(ra.thrust_force_limit, rb.thrust_force_limit);
  EXPECT_EQ(ra.turn_gear, rb.turn_gear);
  EXPECT_EQ(ra.turn_kv, rb.turn_kv);
  EXPECT_EQ(ra.turn_force_limit, rb.turn_force_limit);
  EXPECT_EQ(ra.substep_s, rb.substep_s);
  EXPECT_EQ(ra.substeps, rb.substeps);
  EXPECT_EQ(ra.gravity_m_s2, rb.gravity_m_s2);
  EXPECT_EQ(ra.magnetic_y, rb.magnetic_y);
  const BoxModel &ba = a.box_model, &bb = b.box_model;
  EXPECT_EQ(ba.half_size_m, bb.half_size_m);
  EXPECT_EQ(ba.column_half_size_m, bb.column_half_size_m);
  EXPECT_EQ(ba.column_offset_m, bb.column_offset_m);
  EXPECT_EQ(ba.mass_kg, bb.mass_kg);
  EXPECT_EQ(ba.yaw_inertia_kgm2, bb.yaw_inertia_kgm2);
  EXPECT_EQ(ba.floor_friction, bb.floor_friction);
  EXPECT_EQ(ba.centre_height_m, bb.centre_height_m);
}

// a scratch folder for the error cases, removed afterwards
class TaskPresetFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("ir2l_task_preset_test_") + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  // the PresetError message of loading `text` from a file called `name`
  std::string error_of(const std::string& name, const std::string& text) {
    const std::string path = write(name, text);
    try {
      load_task_preset(path);
    } catch (const PresetError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no PresetError for " << name;
    return {};
  }
  fs::path dir_;
};

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(TaskPreset, ShippedGoalEqualsDefaults) {
  expect_params_eq(load_task_preset(data_path("goal.toml")), default_task_params(Task::goal));
}

TEST(TaskPreset, ShippedButtonsEqualsDefaults) {
  expect_params_eq(load_task_preset(data_path("buttons.toml")), default_task_params(Task::buttons));
}

TEST(TaskPreset, ShippedPushEqualsDefaults) {
  expect_params_eq(load_task_preset(data_path("push.toml")), default_task_params(Task::push));
}

TEST(TaskPreset, ShippedPresetsSpellOutEveryKey) {
  // every key task_preset_text writes (the full set the parser knows) appears in each shipped file
  for (Task t : {Task::goal, Task::buttons, Task::push}) {
    const std::string file = data_path((std::string(task_name(t)) + ".toml").c_str());
    std::ifstream in(file);
    ASSERT_TRUE(in) << file;
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::istringstream ref(task_preset_text(default_task_params(t)));
    std::string line, table;
    while (std::getline(ref, line)) {
      if (line.empty()) continue;
      if (line[0] == '[') {
        table = line.substr(0, line.find(']') + 1);
        EXPECT_TRUE(contains(text, "\n" + table)) << file << " lacks " << table;
        continue;
      }
      const std::string key = line.substr(0, line.find(" ="));
      EXPECT_TRUE(contains(text, "\n" + key + " =")) << file << " lacks " << table << " " << key;
    }
  }
}

TEST(TaskPreset, PresetTextRoundTrips) {
  for (Task t : {Task::goal, Task::buttons, Task::push}) {
    const TaskParams p = default_task_params(t);
    expect_params_eq(parse_task_preset(task_preset_text(p), "roundtrip.toml"), p);
  }
  TaskParams q = default_task_params(Task::goal, false);
  q.quirks.button_may_repeat = false;
  q.reward_clip = 5.5f;
  expect_params_eq(parse_task_preset(task_preset_text(q), "roundtrip.toml"), q);
}

TEST(TaskPreset, MinimalPresetOverridesOnlyWhatItNames) {
  const TaskParams p = parse_task_preset("task = \"push\"\n[rewards]\npush_gate = 0.5\n", "min.toml");
  TaskParams want = default_task_params(Task::push);
  want.push_gate_m = 0.5f;
  expect_params_eq(p, want);
  const TaskParams b = parse_task_preset("task = \"buttons\"\n[robot]\nyaw = 1.25\n", "min.toml");
  EXPECT_TRUE(b.robot_yaw_fixed);
  EXPECT_EQ(b.robot_yaw_rad, 1.25f);
}

TEST_F(TaskPresetFiles, UnknownKeyNamesFileLineAndKey) {
  const std::string msg =
      error_of("unknown.toml", "task = \"goal\"\nnum_steps = 1000\n\n[rewards]\ngoal = 1.0\nbogus_weight = 2.0\n");
  EXPECT_TRUE(contains(msg, "unknown.toml")) << msg;
  EXPECT_TRUE(contains(msg, ":6:")) << msg;
  EXPECT_TRUE(contains(msg, "rewards.bogus_weight")) << msg;
  // a top-level unknown key, and an unknown table
  const std::string top = error_of("top.toml", "task = \"goal\"\nfoo = 3\n");
  EXPECT_TRUE(contains(top, "top.toml:2:")) << top;
  EXPECT_TRUE(contains(top, "foo")) << top;
  const std::string tab = error_of("tab.toml", "task = \"goal\"\n\n[walls]\nnum = 4\n");
  EXPECT_TRUE(contains(tab, "tab.toml:")) << tab;
  EXPECT_TRUE(contains(tab, "walls")) << tab;
}

TEST_F(TaskPresetFiles, WrongTypeNamesFileLineAndKey) {
  const std::string msg = error_of("type.toml", "task = \"buttons\"\n[hazards]\nkeepout = 0.6\nnum = \"eight\"\n");
  EXPECT_TRUE(contains(msg, "type.toml:4:")) << msg;
  EXPECT_TRUE(contains(msg, "hazards.num")) << msg;
  const std::string b = error_of("bool.toml", "task = \"goal\"\n[lidar]\nalias = \"yes\"\n");
  EXPECT_TRUE(contains(b, "bool.toml:3:")) << b;
  EXPECT_TRUE(contains(b, "lidar.alias")) << b;
  const std::string f = error_of("float.toml", "task = \"goal\"\n[goal]\n\nsize = \"big\"\n");
  EXPECT_TRUE(contains(f, "float.toml:4:")) << f;
  EXPECT_TRUE(contains(f, "goal.size")) << f;
  const std::string r = error_of("rect.toml", "task = \"goal\"\nplacements_extents = [1.0, 2.0]\n");
  EXPECT_TRUE(contains(r, "rect.toml:2:")) << r;
  EXPECT_TRUE(contains(r, "placements_extents")) << r;
  const std::string t = error_of("task.toml", "\ntask = \"circle\"\n");
  EXPECT_TRUE(contains(t, "task.toml:2:")) << t;
  EXPECT_TRUE(contains(t, "task")) << t;
}

TEST_F(TaskPresetFiles, SyntaxErrorNamesLine) {
  const std::string msg = error_of("syntax.toml", "task = \"goal\"\nnum_steps = 1000\n[robot\nkeepout = 0.4\n");
  EXPECT_TRUE(contains(msg, "syntax.toml:3:")) << msg;
  const std::string m2 = error_of("syntax2.toml", "task = \"goal\"\n\n\n\nnum_steps = = 5\n");
  EXPECT_TRUE(contains(m2, "syntax2.toml:5:")) << m2;
}

TEST_F(TaskPresetFiles, InvalidValueIsAnError) {
  const std::string msg = error_of("range.toml", "task = \"goal\"\nnum_steps = 0\n");
  EXPECT_TRUE(contains(msg, "range.toml:2:")) << msg;
  EXPECT_TRUE(contains(msg, "num_steps")) << msg;
  const std::string v = error_of("validate.toml", "task = \"push\"\n[buttons]\ngoal_idx = 3\n");
  EXPECT_TRUE(contains(v, "validate.toml")) << v;
  EXPECT_TRUE(contains(v, "button_goal_idx")) << v;
  const std::string missing = error_of("notask.toml", "num_steps = 10\n");
  EXPECT_TRUE(contains(missing, "notask.toml:1:")) << missing;
  EXPECT_TRUE(contains(missing, "task")) << missing;
}

TEST_F(TaskPresetFiles, MissingFileNamesPath) {
  const std::string path = (dir_ / "no_such_preset.toml").string();
  try {
    load_task_preset(path);
    FAIL() << "no error";
  } catch (const PresetError& e) {
    EXPECT_TRUE(contains(e.what(), path)) << e.what();
  }
}

TEST_F(TaskPresetFiles, EditedCopyOfShippedPresetLoads) {
  std::ifstream in(data_path("goal.toml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string from = "num_steps = 1000";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "num_steps = 500");
  const TaskParams p = load_task_preset(write("edited.toml", text));
  TaskParams want = default_task_params(Task::goal);
  want.num_steps = 500;
  expect_params_eq(p, want);
}

}  // namespace
}  // namespace ir2l::sim
