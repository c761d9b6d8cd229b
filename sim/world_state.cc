#include "sim/world_state.h"

#include <cstring>

#include "sim/world.h"
#include "sim/world_impl.h"

namespace ir2l::sim {

void WorldState::resize(int worlds, int padded, int buttons, int hazards) {
  num_worlds = worlds;
  stride = padded;
  num_buttons = buttons;
  num_hazards = hazards;
  const auto n = static_cast<size_t>(padded);
  for (auto* v : {&x, &y, &yaw, &vx, &vy, &wz}) v->assign(n, 0.0);
  for (auto* v : {&acc_fwd, &acc_left, &box_x, &box_y, &box_yaw, &box_vx, &box_vy, &box_wz, &goal_x, &goal_y,
                  &last_dist_goal, &last_dist_box, &last_box_goal})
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
  for (const auto* v : {&acc_fwd, &acc_left, &box_x, &box_y, &box_yaw, &box_vx, &box_vy, &box_wz, &goal_x, &goal_y,
                        &last_dist_goal, &last_dist_box, &last_box_goal})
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

World load_world(const WorldState& s, int w) { return hd::load_world(s, w); }

void store_world(const World& o, WorldState& s, int w) { hd::store_world(o, s, w); }

}  // namespace ir2l::sim
