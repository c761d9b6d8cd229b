#include "io/scene_recorder.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "io/h5.h"

namespace ir2l::io {
namespace {

constexpr std::size_t kPrev = 5;  // box x, y, yaw, goal x, y

template <typename T>
void write_dataset(Group& g, const std::string& name, const std::vector<T>& v, const std::vector<hsize_t>& cols,
                   const std::string& description) {
  hsize_t row = 1;
  for (hsize_t c : cols) row *= c;
  DatasetOptions o;
  o.chunk_rows = std::max<hsize_t>(1, std::min<hsize_t>(65536, (1u << 20) / (row * sizeof(T))));
  Dataset ds = g.create_dataset(name, h5_type<T>(), cols, o);
  const hsize_t rows = row ? static_cast<hsize_t>(v.size()) / row : 0;
  if (rows > 0) ds.append_rows(rows, v.data(), h5_type<T>());
  ds.set_attribute("description", description);
}

}  // namespace

SceneRecorder::SceneRecorder(const sim::TaskParams& task, int num_worlds, int max_episodes)
    : task_(task), m_(num_worlds), max_episodes_(max_episodes) {
  const auto m = static_cast<std::size_t>(m_);
  completed_.assign(m, 0);
  episode_local_.assign(m, 0);
  prev_.assign(kPrev * m, 0.0f);
  prev_button_.assign(m, 0);
}

void SceneRecorder::capture(const sim::WorldState& s) {
  for (int w = 0; w < m_; ++w) {
    const auto i = static_cast<std::size_t>(w);
    float* p = &prev_[kPrev * i];
    p[0] = s.box_x[i];
    p[1] = s.box_y[i];
    p[2] = s.box_yaw[i];
    p[3] = s.goal_x[i];
    p[4] = s.goal_y[i];
    prev_button_[i] = s.goal_button[i];
  }
}

void SceneRecorder::start_episode(const sim::WorldState& s, int w) {
  episode_id_.push_back(static_cast<std::int64_t>(episode_local_[static_cast<std::size_t>(w)]) * m_ + w);
  for (int k = 0; k < task_.hazards_num; ++k) {
    hazards_.push_back(s.hazard_x[s.hazard_index(k, w)]);
    hazards_.push_back(s.hazard_y[s.hazard_index(k, w)]);
  }
  for (int b = 0; b < task_.buttons_num; ++b) {
    buttons_.push_back(s.button_x[s.button_index(b, w)]);
    buttons_.push_back(s.button_y[s.button_index(b, w)]);
  }
}

void SceneRecorder::begin(const sim::WorldState& s) {
  for (int w = 0; w < m_; ++w) start_episode(s, w);
  capture(s);
}

void SceneRecorder::record(const std::uint8_t* done, const sim::WorldState& s) {
  for (int w = 0; w < m_; ++w) {
    const auto i = static_cast<std::size_t>(w);
    if (max_episodes_ > 0 && completed_[i] >= max_episodes_) continue;  // as the writer: not recorded
    const float* p = &prev_[kPrev * i];
    box_pose_.insert(box_pose_.end(), p, p + 3);
    goal_.insert(goal_.end(), p + 3, p + 5);
    goal_button_.push_back(prev_button_[i]);
    if (done[i]) {
      ++completed_[i];
      ++episode_local_[i];
      if (max_episodes_ <= 0 || completed_[i] < max_episodes_) start_episode(s, w);
    }
  }
  capture(s);
}

void SceneRecorder::write(const std::string& path) const {
  File f(path, FileMode::read_write);
  Group g = f.create_group("scene");
  g.set_attribute("description",
                  std::string("what analysis/plot_trajectory.py draws: per transition the box pose, goal and "
                              "correct button at the time of `observations`; per episode its hazards "
                              "and buttons"));
  g.set_attribute("task", std::string(sim::task_name(task_.task)));
  g.set_attribute("hazards_size", static_cast<double>(task_.hazards_size_m));
  g.set_attribute("goal_size", static_cast<double>(task_.goal_size_m));
  g.set_attribute("buttons_size", static_cast<double>(task_.buttons_size_m));
  g.set_attribute("box_half_size", static_cast<double>(task_.box_model.half_size_m));
  g.set_attribute("robot_radius", static_cast<double>(task_.robot_model.sphere_radius_m));
  const sim::Rect& e = task_.placements_extents;
  g.set_attribute("placements_extents", nlohmann::json({e.x0, e.y0, e.x1, e.y1}).dump());
  g.set_attribute("committed_transitions", rows());
  const auto H = static_cast<hsize_t>(task_.hazards_num), B = static_cast<hsize_t>(task_.buttons_num);
  write_dataset(g, "box_pose", box_pose_, {3}, "box centre x, y, yaw (world frame)");
  write_dataset(g, "goal", goal_, {2}, "goal centre x, y (Task Buttons: the correct button is goal_button)");
  write_dataset(g, "goal_button", goal_button_, {}, "index of the correct button");
  Group eg = g.create_group("episodes");
  write_dataset(eg, "episode_id", episode_id_, {}, "the id in episode_ids of every episode with recorded rows");
  // absent when the task has none (HDF5 chunks cannot have a zero dimension)
  if (H > 0) write_dataset(eg, "hazards", hazards_, {H, 2}, "hazard centres x, y of the episode");
  if (B > 0) write_dataset(eg, "buttons", buttons_, {B, 2}, "button centres x, y of the episode");
  f.flush();
  f.close();
}

}  // namespace ir2l::io
