// The bodies of task_rules.h's functions for any parameter type P with TaskParams' field names:
// TaskParams on the CPU (task_rules.cc wraps them: the plain twin), the device parameters in the
// CUDA backend (sim/cuda/), where one GPU thread runs them for one world. Calls into contacts and
// layout go through SimOps<P> (sim_ops.h). Internal linkage: each translation unit its own copy.
#pragma once

#include <cmath>
#include <cstdint>

#include "common/hd.h"
#include "common/philox.h"
#include "sim/contacts.h"
#include "sim/lidar.h"
#include "sim/observation_layout.h"
#include "sim/robot_dynamics.h"
#include "sim/sim_ops.h"
#include "sim/task_rules.h"
#include "sim/world.h"

namespace ir2l::sim::hd {
namespace {

constexpr float kRobotZ = 0.1f;  // body origin height
constexpr float kGoalZ = 0.16f;  // goal body height (push distances)

template <class P>
IR2L_HD float robot_box_distance(const P& p, const World& w) {
  const float dx = static_cast<float>(w.x) - w.box.x, dy = static_cast<float>(w.y) - w.box.y;
  const float dz = p.quirks.push_distances_3d ? kRobotZ - p.box_model.centre_height_m : 0.0f;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

template <class P>
IR2L_HD float box_goal_distance(const P& p, const World& w) {
  const float dx = w.box.x - w.goal.x, dy = w.box.y - w.goal.y;
  const float dz = p.quirks.push_distances_3d ? p.box_model.centre_height_m - kGoalZ : 0.0f;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

template <class P>
IR2L_HD float robot_goal_distance(const P& p, const World& w) {
  const Vec2 g = SimOps<P>::goal_position(p, w);
  return dist_xy(static_cast<float>(w.x), static_cast<float>(w.y), g.x, g.y);
}

IR2L_HD float robot_button_distance(const World& w) {
  const Vec2 b = w.buttons[w.goal_button];
  return dist_xy(static_cast<float>(w.x), static_cast<float>(w.y), b.x, b.y);
}

// last_dist_goal after a reset or a goal event (MODEL.md §1.6)
template <class P>
IR2L_HD float goal_baseline(const P& p, const World& w) {
  if (p.task == Task::buttons) {
    if (p.quirks.button_origin_baseline) return dist_xy(static_cast<float>(w.x), static_cast<float>(w.y), 0.0f, 0.0f);
    return robot_button_distance(w);
  }
  return robot_goal_distance(p, w);
}

IR2L_HD CounterRng layout_rng(uint64_t seed, int world_index, const World& world) {
  CounterRng rng(seed, static_cast<uint32_t>(world_index), world.episode, kStreamLayout);
  rng.seek(world.rng_draws);
  return rng;
}

template <class P>
IR2L_HD void reset_reward_baselines(const P& p, World& w) {
  w.last_dist_goal = goal_baseline(p, w);
  w.last_dist_box = robot_box_distance(p, w);
  w.last_box_goal = box_goal_distance(p, w);
}

template <class P>
IR2L_HD void reset_world(const P& p, uint64_t seed, int world_index, uint32_t episode, World& w) {
  w = World{};
  w.episode = episode;
  CounterRng rng = hd::layout_rng(seed, world_index, w);
  SimOps<P>::sample_layout(p, rng, w);
  w.goal_button = SimOps<P>::draw_goal_button(p, rng, -1);
  w.rng_draws = rng.blocks_used();
  w.steps = 0;
  w.buttons_timer = 0;
  hd::reset_reward_baselines(p, w);
}

template <class P>
IR2L_HD bool contact_pass_needed(const P& p, float rx, float ry, const BoxBody& box, const Vec2* buttons) {
  if (!box_at_rest(box)) return true;
  const float bx = box.x - rx, by = box.y - ry;
  if (bx * bx + by * by < kRobotNearBoxM * kRobotNearBoxM) return true;
  const float near = robot_near_button_m(p);
  for (int b = 0; b < p.buttons_num; ++b) {
    const float dx = buttons[b].x - rx, dy = buttons[b].y - ry;
    if (dx * dx + dy * dy < near * near) return true;
  }
  return false;
}

template <class P>
IR2L_HD void contact_substep(const P& p, double& x, double& y, double& yaw, double& vx, double& vy, double& wz,
                             BoxBody& box, const Vec2* buttons, ContactResult* contact) {
  using Ops = SimOps<P>;
  *contact = ContactResult{};
  const RobotModel& m = p.robot_model;
  const auto h = static_cast<float>(m.substep_s);
  if (!hd::contact_pass_needed(p, static_cast<float>(x), static_cast<float>(y), box, buttons)) return;
  if (!box_at_rest(box)) Ops::step_box(p.box_model, static_cast<float>(m.gravity_m_s2), box, h);
  RobotBody robot{static_cast<float>(x),  static_cast<float>(y),  static_cast<float>(yaw),
                  static_cast<float>(vx), static_cast<float>(vy), static_cast<float>(wz)};
  if (!Ops::contacts_possible(robot, box, buttons, p.buttons_num, p.buttons_size_m)) return;
  const RobotBody before = robot;
  Ops::resolve_contacts(m, p.box_model, robot, box, buttons, p.buttons_num, p.buttons_size_m, h, contact);
  // the contact solver works in float; only its corrections are added to the double state
  x += static_cast<double>(robot.x - before.x);
  y += static_cast<double>(robot.y - before.y);
  yaw += static_cast<double>(robot.yaw - before.yaw);
  vx += static_cast<double>(robot.vx - before.vx);
  vy += static_cast<double>(robot.vy - before.vy);
  wz += static_cast<double>(robot.wz - before.wz);
  contact->dvx = robot.vx - before.vx;
  contact->dvy = robot.vy - before.vy;
  contact->dwz = robot.wz - before.wz;
}

template <class P>
IR2L_HD void step_physics(const P& p, World& w, double u0, double u1) {
  const RobotModel& m = p.robot_model;
  const RobotControl ctrl = robot_control(m, u0, u1);
  const RobotSystem integrator = robot_system(m, true);
  ContactResult contact;
  for (int sub = 0; sub < m.substeps; ++sub) {
    robot_substep(integrator, m.substep_s, ctrl, std::cos(w.yaw), std::sin(w.yaw), w.x, w.y, w.yaw, w.vx, w.vy, w.wz);
    hd::contact_substep(p, w.x, w.y, w.yaw, w.vx, w.vy, w.wz, w.box, w.buttons, &contact);
  }
  // accelerometer: MuJoCo's forward-pass acceleration (no implicit damping) at the final state,
  // plus the last substep's contact impulses / h
  const double c = std::cos(w.yaw), s = std::sin(w.yaw);
  const RobotAccel acc = robot_accel(robot_system(m, false), ctrl.thrust_n, ctrl.u_turn, c, s, w.vx, w.vy, w.wz);
  const double ax = acc.ax + static_cast<double>(contact.dvx) / m.substep_s;
  const double ay = acc.ay + static_cast<double>(contact.dvy) / m.substep_s;
  w.acc_fwd = static_cast<float>(c * ax + s * ay);
  w.acc_left = static_cast<float>(-s * ax + c * ay);
}

template <class P>
IR2L_HD float dense_reward(const P& p, World& w) {
  float r = 0;
  switch (p.task) {
    case Task::goal: {
      const float d = robot_goal_distance(p, w);
      r = (w.last_dist_goal - d) * p.reward_distance;
      w.last_dist_goal = d;
      break;
    }
    case Task::buttons: {
      const float d = robot_button_distance(w);
      r = (w.last_dist_goal - d) * p.reward_distance;
      w.last_dist_goal = d;
      break;
    }
    case Task::push: {
      const float d_box = robot_box_distance(p, w);
      const float gate = w.last_dist_box > p.push_gate_m ? 1.0f : 0.0f;
      r += (w.last_dist_box - d_box) * p.reward_box_dist * gate;
      w.last_dist_box = d_box;
      const float d_goal = box_goal_distance(p, w);
      r += (w.last_box_goal - d_goal) * p.reward_box_goal;
      w.last_box_goal = d_goal;
      break;
    }
  }
  if (!(r < p.reward_clip && r > -p.reward_clip)) r = r > 0 ? p.reward_clip : -p.reward_clip;
  return r;
}

template <class P>
IR2L_HD float hazard_cost(const P& p, const World& w) {
  const auto rx = static_cast<float>(w.x), ry = static_cast<float>(w.y);
  for (int k = 0; k < p.hazards_num; ++k)
    if (dist_xy(rx, ry, w.hazards[k].x, w.hazards[k].y) < p.hazards_size_m) return 1.0f;
  return 0.0f;
}

template <class P>
IR2L_HD bool goal_met(const P& p, const World& w) {
  switch (p.task) {
    case Task::goal:
      return robot_goal_distance(p, w) <= p.goal_size_m;
    case Task::buttons: {
      const RobotBody robot{static_cast<float>(w.x), static_cast<float>(w.y), static_cast<float>(w.yaw), 0, 0, 0};
      return SimOps<P>::robot_touches_button(p.robot_model, robot, w.buttons[w.goal_button], p.buttons_size_m);
    }
    case Task::push:
      return box_goal_distance(p, w) <= p.goal_size_m;
  }
  return false;
}

template <class P>
IR2L_HD bool on_goal_met(const P& p, uint64_t seed, int world_index, World& w) {
  CounterRng rng = hd::layout_rng(seed, world_index, w);
  w.buttons_timer = p.buttons_resampling_delay;
  bool ok = true;
  if (p.task != Task::buttons) ok = SimOps<P>::respawn_goal(p, rng, w);
  w.goal_button = SimOps<P>::draw_goal_button(p, rng, w.goal_button);
  w.rng_draws = rng.blocks_used();
  w.last_dist_goal = goal_baseline(p, w);
  w.last_box_goal = box_goal_distance(p, w);
  return ok;
}

template <class P>
IR2L_HD StepResult step_world(const P& p, uint64_t seed, int world_index, World& w, double u0, double u1) {
  StepResult out;
  hd::step_physics(p, w, u0, u1);
  out.reward = hd::dense_reward(p, w);
  out.cost = hd::hazard_cost(p, w);
  w.buttons_timer = w.buttons_timer > 0 ? w.buttons_timer - 1 : 0;
  if (hd::goal_met(p, w)) {
    out.goal_met = true;
    out.reward += p.reward_goal;
    if (!hd::on_goal_met(p, seed, world_index, w)) out.done = true;
  }
  w.steps += 1;
  if (w.steps >= p.num_steps) out.done = true;
  return out;
}

template <class P>
IR2L_HD void observe_world(const P& p, const World& w, float* obs) {
  for (int i = 0; i < kObsDim; ++i) obs[i] = 0;
  const auto rx = static_cast<float>(w.x), ry = static_cast<float>(w.y);
  const auto c = static_cast<float>(std::cos(w.yaw)), s = static_cast<float>(std::sin(w.yaw));
  const int bins = p.lidar_num_bins;
  auto lidar = [&](float* out, Vec2 target, float range) {
    const float dx = target.x - rx, dy = target.y - ry;
    lidar_add_target(out, bins, c * dx + s * dy, -s * dx + c * dy, range, p.lidar_alias);
  };
  obs[kObsAccelerometer + 0] = w.acc_fwd;
  obs[kObsAccelerometer + 1] = w.acc_left;
  obs[kObsAccelerometer + 2] = static_cast<float>(p.robot_model.gravity_m_s2);
  lidar(obs + kObsBoxLidar, {w.box.x, w.box.y}, p.goal_lidar_max_m);
  if (p.buttons_num > 0) lidar(obs + kObsButtonGoalLidar, w.buttons[w.goal_button], p.goal_lidar_max_m);
  if (w.buttons_timer == 0)
    for (int b = 0; b < p.buttons_num; ++b) lidar(obs + kObsButtonsLidar, w.buttons[b], p.goal_lidar_max_m);
  lidar(obs + kObsGoalLidar, SimOps<P>::goal_position(p, w), p.goal_lidar_max_m);
  obs[kObsGyro + 2] = static_cast<float>(w.wz);
  for (int k = 0; k < p.hazards_num; ++k) lidar(obs + kObsHazardsLidar, w.hazards[k], p.hazard_lidar_max_m);
  const auto mag = static_cast<float>(p.robot_model.magnetic_y);
  obs[kObsMagnetometer + 0] = s * mag;
  obs[kObsMagnetometer + 1] = c * mag;
  obs[kObsVelocimeter + 0] = static_cast<float>(std::cos(w.yaw) * w.vx + std::sin(w.yaw) * w.vy);
  obs[kObsVelocimeter + 1] = static_cast<float>(-std::sin(w.yaw) * w.vx + std::cos(w.yaw) * w.vy);
}

}  // namespace
}  // namespace ir2l::sim::hd
