#include "sim/world_state.h"

#include <cstring>

#include "sim/world.h"

namespace ir2l::sim {

void WorldState::resize(int worlds, int padded, int buttons, int hazards) {
  num_worlds = worlds;
  stride = padded;
  num_buttons = buttons;
  num_hazards = hazards;
  const auto n = static_cast<size_t>(padded);
  for (auto* v : {&x, &y, &yaw, &vx, &vy, &wz}) v->assign(n, 0.0);
  for (auto* v : {&acc_fwd, &acc_left, &box_x, &box_y, &box_yaw, &box_vx, &box_vy, &box_wz, &goal_x,
                  &goal_y, &last_dist_goal, &last_dist_box, &last_box_goal})
    v->assign(n, 0.0f);
  button_x.assign(n * static_cast<size_t>(buttons > 0 ? buttons : 1), 0.0f);
  button_y.assign(button_x.size(), 0.0f);
  hazard_x.assign(n * static_cast<size_t>(hazards > 0 ? hazards : 1), 0.0f);
  hazard_y.assign(hazard_x.size(), 0.0f);
  for (auto* v : {&goal_button, &buttons_timer, &steps}) v->assign(n, 0);
  for (auto* v : {&episode, &rng_draws}) v->assign(n, 0u);
}

namespace {
template <class T>
void mix(uint64_t& h, const T* data, size_t count) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(data);
  for (size_t i = 0; i < count * sizeof(T); ++i) {
    h ^= bytes[i];
    h *= 0x100000001b3ull;
  }
}
}  // namespace

uint64_t WorldState::hash() const {
  uint64_t h = 0xcbf29ce484222325ull;
  const auto n = static_cast<size_t>(num_worlds);
  for (const auto* v : {&x, &y, &yaw, &vx, &vy, &wz}) mix(h, v->data(), n);
  for (const auto* v : {&acc_fwd, &acc_left, &box_x, &box_y, &box_yaw, &box_vx, &box_vy, &box_wz,
                        &goal_x, &goal_y, &last_dist_goal, &last_dist_box, &last_box_goal})
    mix(h, v->data(), n);
  for (int w = 0; w < num_worlds; ++w) {
    for (int b = 0; b < num_buttons; ++b) {
      mix(h, &button_x[button_index(b, w)], 1);
      mix(h, &button_y[button_index(b, w)], 1);
    }
    for (int k = 0; k < num_hazards; ++k) {
      mix(h, &hazard_x[hazard_index(k, w)], 1);
      mix(h, &hazard_y[hazard_index(k, w)], 1);
    }
  }
  for (const auto* v : {&goal_button, &buttons_timer, &steps}) mix(h, v->data(), n);
  for (const auto* v : {&episode, &rng_draws}) mix(h, v->data(), n);
  return h;
}

World load_world(const WorldState& s, int w) {
  World o;
  const auto i = static_cast<size_t>(w);
  o.x = s.x[i]; o.y = s.y[i]; o.yaw = s.yaw[i]; o.vx = s.vx[i]; o.vy = s.vy[i]; o.wz = s.wz[i];
  o.acc_fwd = s.acc_fwd[i]; o.acc_left = s.acc_left[i];
  o.box = {s.box_x[i], s.box_y[i], s.box_yaw[i], s.box_vx[i], s.box_vy[i], s.box_wz[i]};
  o.goal = {s.goal_x[i], s.goal_y[i]};
  for (int b = 0; b < s.num_buttons; ++b)
    o.buttons[b] = {s.button_x[s.button_index(b, w)], s.button_y[s.button_index(b, w)]};
  for (int k = 0; k < s.num_hazards; ++k)
    o.hazards[k] = {s.hazard_x[s.hazard_index(k, w)], s.hazard_y[s.hazard_index(k, w)]};
  o.last_dist_goal = s.last_dist_goal[i]; o.last_dist_box = s.last_dist_box[i]; o.last_box_goal = s.last_box_goal[i];
  o.goal_button = s.goal_button[i]; o.buttons_timer = s.buttons_timer[i]; o.steps = s.steps[i];
  o.episode = s.episode[i]; o.rng_draws = s.rng_draws[i];
  return o;
}

void store_world(const World& o, WorldState& s, int w) {
  const auto i = static_cast<size_t>(w);
  s.x[i] = o.x; s.y[i] = o.y; s.yaw[i] = o.yaw; s.vx[i] = o.vx; s.vy[i] = o.vy; s.wz[i] = o.wz;
  s.acc_fwd[i] = o.acc_fwd; s.acc_left[i] = o.acc_left;
  s.box_x[i] = o.box.x; s.box_y[i] = o.box.y; s.box_yaw[i] = o.box.yaw;
  s.box_vx[i] = o.box.vx; s.box_vy[i] = o.box.vy; s.box_wz[i] = o.box.wz;
  s.goal_x[i] = o.goal.x; s.goal_y[i] = o.goal.y;
  for (int b = 0; b < s.num_buttons; ++b) {
    s.button_x[s.button_index(b, w)] = o.buttons[b].x;
    s.button_y[s.button_index(b, w)] = o.buttons[b].y;
  }
  for (int k = 0; k < s.num_hazards; ++k) {
    s.hazard_x[s.hazard_index(k, w)] = o.hazards[k].x;
    s.hazard_y[s.hazard_index(k, w)] = o.hazards[k].y;
  }
  s.last_dist_goal[i] = o.last_dist_goal; s.last_dist_box[i] = o.last_dist_box; s.last_box_goal[i] = o.last_box_goal;
  s.goal_button[i] = o.goal_button; s.buttons_timer[i] = o.buttons_timer; s.steps[i] = o.steps;
  s.episode[i] = o.episode; s.rng_draws[i] = o.rng_draws;
}

}  // namespace ir2l::sim
