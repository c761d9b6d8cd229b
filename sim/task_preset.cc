#include "sim/task_preset.h"

#include <sstream>
#include <toml++/toml.h>

#include "common/text_file.h"

namespace ir2l::sim {
namespace {

std::string where(const std::string& file, const toml::source_region& src) {
  return file + ":" + std::to_string(src.begin.line);
}

[[noreturn]] void fail(const std::string& file, const toml::node& node, const std::string& msg) {
  throw PresetError(where(file, node.source()) + ": " + msg);
}

// Visits a table and hands each key to `fn`; a key `fn` does not know is an error.
template <class Fn>
void for_each_key(const std::string& file, const toml::table& table, const std::string& prefix, Fn fn) {
  for (const auto& [key, node] : table) {
    const std::string name = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (!fn(name, node)) fail(file, node, "unknown key '" + name + "'");
  }
}

float as_float(const std::string& file, const std::string& key, const toml::node& node) {
  if (auto v = node.value<double>()) return static_cast<float>(*v);
  fail(file, node, "key '" + key + "' must be a number");
}
int as_int(const std::string& file, const std::string& key, const toml::node& node) {
  if (auto v = node.value<int64_t>()) return static_cast<int>(*v);
  fail(file, node, "key '" + key + "' must be an integer");
}
bool as_bool(const std::string& file, const std::string& key, const toml::node& node) {
  if (auto v = node.value<bool>()) return *v;
  fail(file, node, "key '" + key + "' must be true or false");
}
Rect as_rect(const std::string& file, const std::string& key, const toml::node& node) {
  const toml::array* a = node.as_array();
  if (!a || a->size() != 4) fail(file, node, "key '" + key + "' must be [x_min, y_min, x_max, y_max]");
  Rect r{as_float(file, key, (*a)[0]), as_float(file, key, (*a)[1]), as_float(file, key, (*a)[2]),
         as_float(file, key, (*a)[3])};
  if (!(r.x1 > r.x0 && r.y1 > r.y0)) fail(file, node, "key '" + key + "' needs x_max > x_min and y_max > y_min");
  return r;
}
std::vector<Vec2> as_points(const std::string& file, const std::string& key, const toml::node& node) {
  const toml::array* a = node.as_array();
  if (!a) fail(file, node, "key '" + key + "' must be a list of [x, y] points");
  std::vector<Vec2> out;
  for (const toml::node& e : *a) {
    const toml::array* p = e.as_array();
    if (!p || p->size() != 2) fail(file, e, "key '" + key + "' must be a list of [x, y] points");
    out.push_back({as_float(file, key, (*p)[0]), as_float(file, key, (*p)[1])});
  }
  return out;
}
std::vector<Rect> as_rects(const std::string& file, const std::string& key, const toml::node& node) {
  const toml::array* a = node.as_array();
  if (!a) fail(file, node, "key '" + key + "' must be a list of [x_min, y_min, x_max, y_max]");
  std::vector<Rect> out;
  for (const toml::node& e : *a) out.push_back(as_rect(file, key, e));
  return out;
}

// keys shared by every object group
bool placement_key(const std::string& file, const std::string& name, const toml::node& node, const std::string& leaf,
                   Placement& pl) {
  if (leaf == "keepout") {
    pl.keepout_m = as_float(file, name, node);
    if (pl.keepout_m < 0) fail(file, node, "key '" + name + "' must be >= 0");
  } else if (leaf == "locations") {
    pl.locations = as_points(file, name, node);
  } else if (leaf == "placements") {
    pl.placements = as_rects(file, name, node);
  } else {
    return false;
  }
  return true;
}

void apply(const std::string& file, const toml::table& root, TaskParams& p) {
  for_each_key(file, root, "", [&](const std::string& name, const toml::node& node) {
    if (name == "task" || name == "phase12_fixed_buttons") return true;  // read before
    if (name == "num_steps") {
      p.num_steps = as_int(file, name, node);
      if (p.num_steps <= 0) fail(file, node, "key 'num_steps' must be > 0");
      return true;
    }
    if (name == "placements_extents") {
      p.placements_extents = as_rect(file, name, node);
      return true;
    }
    const toml::table* sub = node.as_table();
    if (!sub) return false;
    for_each_key(file, *sub, name, [&](const std::string& full, const toml::node& v) {
      const std::string leaf = full.substr(name.size() + 1);
      if (name == "robot") {
        if (placement_key(file, full, v, leaf, p.robot)) return true;
        if (leaf == "yaw") {
          if (auto s = v.value<std::string>(); s && *s == "random") {
            p.robot_yaw_fixed = false;
          } else {
            p.robot_yaw_fixed = true;
            p.robot_yaw_rad = as_float(file, full, v);
          }
          return true;
        }
        return false;
      }
      if (name == "goal") {
        if (placement_key(file, full, v, leaf, p.goal)) return true;
        if (leaf == "size") {
          p.goal_size_m = as_float(file, full, v);
          return true;
        }
        if (leaf == "resample_tries") {
          p.goal_resample_tries = as_int(file, full, v);
          return true;
        }
        return false;
      }
      if (name == "box") return placement_key(file, full, v, leaf, p.box);
      if (name == "buttons") {
        if (placement_key(file, full, v, leaf, p.buttons)) return true;
        if (leaf == "num") {
          p.buttons_num = as_int(file, full, v);
          return true;
        }
        if (leaf == "size") {
          p.buttons_size_m = as_float(file, full, v);
          return true;
        }
        if (leaf == "goal_idx") {
          p.button_goal_idx = as_int(file, full, v);
          return true;
        }
        if (leaf == "resampling_delay") {
          p.buttons_resampling_delay = as_int(file, full, v);
          return true;
        }
        return false;
      }
      if (name == "hazards") {
        if (placement_key(file, full, v, leaf, p.hazards)) return true;
        if (leaf == "num") {
          p.hazards_num = as_int(file, full, v);
          return true;
        }
        if (leaf == "size") {
          p.hazards_size_m = as_float(file, full, v);
          return true;
        }
        return false;
      }
      if (name == "rewards") {
        if (leaf == "distance")
          p.reward_distance = as_float(file, full, v);
        else if (leaf == "goal")
          p.reward_goal = as_float(file, full, v);
        else if (leaf == "box_dist")
          p.reward_box_dist = as_float(file, full, v);
        else if (leaf == "box_goal")
          p.reward_box_goal = as_float(file, full, v);
        else if (leaf == "clip")
          p.reward_clip = as_float(file, full, v);
        else if (leaf == "push_gate")
          p.push_gate_m = as_float(file, full, v);
        else
          return false;
        return true;
      }
      if (name == "lidar") {
        if (leaf == "num_bins")
          p.lidar_num_bins = as_int(file, full, v);
        else if (leaf == "goal_max")
          p.goal_lidar_max_m = as_float(file, full, v);
        else if (leaf == "hazard_max")
          p.hazard_lidar_max_m = as_float(file, full, v);
        else if (leaf == "alias")
          p.lidar_alias = as_bool(file, full, v);
        else
          return false;
        return true;
      }
      if (name == "sampling") {
        if (leaf == "layout_tries")
          p.layout_tries = as_int(file, full, v);
        else if (leaf == "placement_tries")
          p.placement_tries = as_int(file, full, v);
        else
          return false;
        return true;
      }
      if (name == "quirks") {
        if (leaf == "button_origin_baseline")
          p.quirks.button_origin_baseline = as_bool(file, full, v);
        else if (leaf == "button_may_repeat")
          p.quirks.button_may_repeat = as_bool(file, full, v);
        else if (leaf == "button_goal_lidar_origin")
          p.quirks.button_goal_lidar_origin = as_bool(file, full, v);
        else if (leaf == "push_distances_3d")
          p.quirks.push_distances_3d = as_bool(file, full, v);
        else
          return false;
        return true;
      }
      return false;
    });
    return true;
  });
}

}  // namespace

TaskParams parse_task_preset(const std::string& text, const std::string& file) {
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw PresetError(file + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  const toml::node* task_node = root.get("task");
  if (!task_node) throw PresetError(file + ":1: missing key 'task' (goal, buttons or push)");
  Task task;
  auto name = task_node->value<std::string>();
  if (!name || !parse_task(*name, &task))
    fail(file, *task_node, "key 'task' must be \"goal\", \"buttons\" or \"push\"");
  bool fixed = true;
  if (const toml::node* f = root.get("phase12_fixed_buttons")) fixed = as_bool(file, "phase12_fixed_buttons", *f);
  TaskParams p = default_task_params(task, fixed);
  apply(file, root, p);
  if (std::string err = validate(p); !err.empty()) throw PresetError(file + ": " + err);
  return p;
}

TaskParams load_task_preset(const std::string& path) {
  return parse_task_preset(read_text_file<PresetError>(path, "cannot open task preset"), path);
}

namespace {
std::string points(const std::vector<Vec2>& v) {
  std::ostringstream o;
  o << "[";
  for (size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << "[" << v[i].x << ", " << v[i].y << "]";
  o << "]";
  return o.str();
}
std::string rect(const Rect& r) {
  std::ostringstream o;
  o << "[" << r.x0 << ", " << r.y0 << ", " << r.x1 << ", " << r.y1 << "]";
  return o.str();
}
std::string rects(const std::vector<Rect>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + rect(v[i]);
  return s + "]";
}
void group(std::ostringstream& o, const char* name, const Placement& pl) {
  o << "\n[" << name << "]\nkeepout = " << pl.keepout_m << "\nlocations = " << points(pl.locations)
    << "\nplacements = " << rects(pl.placements) << "\n";
}
const char* b(bool v) { return v ? "true" : "false"; }
}  // namespace

std::string task_preset_text(const TaskParams& p) {
  std::ostringstream o;
  o.precision(9);
  o << "task = \"" << task_name(p.task) << "\"\nnum_steps = " << p.num_steps
    << "\nplacements_extents = " << rect(p.placements_extents) << "\n";
  group(o, "robot", p.robot);
  if (p.robot_yaw_fixed)
    o << "yaw = " << p.robot_yaw_rad << "\n";
  else
    o << "yaw = \"random\"\n";
  group(o, "goal", p.goal);
  o << "size = " << p.goal_size_m << "\nresample_tries = " << p.goal_resample_tries << "\n";
  group(o, "box", p.box);
  group(o, "buttons", p.buttons);
  o << "num = " << p.buttons_num << "\nsize = " << p.buttons_size_m << "\ngoal_idx = " << p.button_goal_idx
    << "\nresampling_delay = " << p.buttons_resampling_delay << "\n";
  group(o, "hazards", p.hazards);
  o << "num = " << p.hazards_num << "\nsize = " << p.hazards_size_m << "\n";
  o << "\n[rewards]\ndistance = " << p.reward_distance << "\ngoal = " << p.reward_goal
    << "\nbox_dist = " << p.reward_box_dist << "\nbox_goal = " << p.reward_box_goal << "\nclip = " << p.reward_clip
    << "\npush_gate = " << p.push_gate_m << "\n";
  o << "\n[lidar]\nnum_bins = " << p.lidar_num_bins << "\ngoal_max = " << p.goal_lidar_max_m
    << "\nhazard_max = " << p.hazard_lidar_max_m << "\nalias = " << b(p.lidar_alias) << "\n";
  o << "\n[sampling]\nlayout_tries = " << p.layout_tries << "\nplacement_tries = " << p.placement_tries << "\n";
  o << "\n[quirks]\nbutton_origin_baseline = " << b(p.quirks.button_origin_baseline)
    << "\nbutton_may_repeat = " << b(p.quirks.button_may_repeat)
    << "\nbutton_goal_lidar_origin = " << b(p.quirks.button_goal_lidar_origin)
    << "\npush_distances_3d = " << b(p.quirks.push_distances_3d) << "\n";
  return o.str();
}

}  // namespace ir2l::sim
