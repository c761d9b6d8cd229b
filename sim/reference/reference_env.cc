#include "sim/reference/reference_env.h"

#include <omp.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "common/aligned.h"
#include "sim/robot_dynamics.h"
#include "sim/task_rules.h"

namespace ir2l::sim::reference {
namespace {

float sanitize(float u) { return u == u ? u : 0.0f; }

}  // namespace

ReferenceEnv::ReferenceEnv(const TaskParams& params, int num_worlds, uint64_t seed, ReferenceEnvOptions options)
    : params_(params),
      substep_model_(params.robot_model),
      num_worlds_(num_worlds),
      stride_(round_up(num_worlds > 0 ? num_worlds : 1, kBlock)),
      seed_(seed),
      options_(options) {
  if (num_worlds <= 0)
    throw std::invalid_argument("number of worlds must be > 0 (got " + std::to_string(num_worlds) + ")");
  if (std::string err = validate(params); !err.empty()) throw std::invalid_argument("task parameters: " + err);
  if (params.buttons_num > 32) throw std::invalid_argument("ReferenceEnv: at most 32 buttons");
  // Box2DWorld::step runs robot_model.substeps Box2D steps; with 1 the env step below drives the
  // substeps itself and sees the state before the last one (accelerometer contact term)
  substep_model_.substeps = 1;
  worlds_.resize(static_cast<size_t>(num_worlds));
}

int ReferenceEnv::threads() const { return options_.num_threads > 0 ? options_.num_threads : omp_get_max_threads(); }

Box2DWorld ReferenceEnv::make_box2d(const World& w) const {
  ReferenceScene scene;
  scene.robot = RobotBody{static_cast<float>(w.x),  static_cast<float>(w.y),  static_cast<float>(w.yaw),
                          static_cast<float>(w.vx), static_cast<float>(w.vy), static_cast<float>(w.wz)};
  scene.box = w.box;  // every task has the box (MODEL.md §1)
  scene.with_box = true;
  scene.buttons.assign(w.buttons, w.buttons + params_.buttons_num);
  scene.button_radius_m = params_.buttons_size_m;
  scene.hazards.assign(w.hazards, w.hazards + params_.hazards_num);
  scene.hazard_radius_m = params_.hazards_size_m;
  return Box2DWorld(substep_model_, params_.box_model, scene, options_.physics);
}

void ReferenceEnv::reset_one(int w, uint32_t episode) {
  World& world = worlds_[static_cast<size_t>(w)];
  sim::reset_world(params_, seed_, w, episode, world);
}

void ReferenceEnv::reset(float* obs) {
  const int n = num_worlds_;
  box2d_.clear();
#pragma omp parallel for schedule(static) num_threads(threads())
  for (int w = 0; w < n; ++w) reset_one(w, 0);
  // b2World construction allocates; done serially (the vector is filled in order)
  box2d_.reserve(static_cast<size_t>(n));
  for (int w = 0; w < n; ++w) box2d_.push_back(make_box2d(worlds_[static_cast<size_t>(w)]));
  if (obs) observe(obs);
}

void ReferenceEnv::observe(float* obs) const {
  const int n = num_worlds_;
  const auto stride = static_cast<size_t>(stride_);
#pragma omp parallel for schedule(static) num_threads(threads())
  for (int w = 0; w < n; ++w) {
    float o[kObsDim];
    observe_world(params_, worlds_[static_cast<size_t>(w)], o);
    for (int f = 0; f < kObsDim; ++f) obs[static_cast<size_t>(f) * stride + static_cast<size_t>(w)] = o[f];
  }
}

void ReferenceEnv::step(const float* actions, const StepOutput& out) {
  if (!actions || !out.obs || !out.reward || !out.cost || !out.done)
    throw std::invalid_argument("ReferenceEnv::step: actions, obs, reward, cost and done are required");
  if (box2d_.size() != static_cast<size_t>(num_worlds_))
    throw std::logic_error("ReferenceEnv::step: call reset() first");
  const int n = num_worlds_;
  const auto stride = static_cast<size_t>(stride_);
  const RobotModel& m = params_.robot_model;
  const RobotSystem integrator = robot_system(m, true);
  const RobotSystem forward = robot_system(m, false);
  const double h = m.substep_s;
#pragma omp parallel for schedule(static) num_threads(threads())
  for (int wi = 0; wi < n; ++wi) {
    const auto i = static_cast<size_t>(wi);
    World& w = worlds_[i];
    Box2DWorld& b2 = box2d_[i];
    const float u0 = sanitize(actions[i]), u1 = sanitize(actions[stride + i]);
    const RobotControl ctrl = robot_control(m, u0, u1);

    // ---- physics: Box2D in place of step_physics (MODEL.md §1.4 step 2)
    for (int sub = 0; sub + 1 < m.substeps; ++sub) b2.step(u0, u1);
    const RobotBody pre = b2.robot();
    b2.step(u0, u1);
    const RobotBody r = b2.robot();
    w.x = r.x;
    w.y = r.y;
    w.yaw = r.yaw;
    w.vx = r.vx;
    w.vy = r.vy;
    w.wz = r.wz;
    w.box = b2.box();
    // accelerometer: the twin's forward acceleration at the final state, plus the last substep's
    // contact velocity change (what Box2D's step did beyond the free dynamics) / h while touching
    const double c = std::cos(w.yaw), s = std::sin(w.yaw);
    const RobotAccel acc = robot_accel(forward, ctrl.thrust_n, ctrl.u_turn, c, s, w.vx, w.vy, w.wz);
    double ax = acc.ax, ay = acc.ay;
    if (contact_pass_needed(params_, pre.x, pre.y, w.box, w.buttons) &&
        (b2.touched_buttons() != 0 || b2.robot_touches_box())) {
      const RobotAccel free =
          robot_accel(integrator, ctrl.thrust_n, ctrl.u_turn, std::cos(static_cast<double>(pre.yaw)),
                      std::sin(static_cast<double>(pre.yaw)), pre.vx, pre.vy, pre.wz);
      ax += (static_cast<double>(r.vx) - pre.vx) / h - free.ax;
      ay += (static_cast<double>(r.vy) - pre.vy) / h - free.ay;
    }
    w.acc_fwd = static_cast<float>(c * ax + s * ay);
    w.acc_left = static_cast<float>(-s * ax + c * ay);

    // ---- task rules, in the order of sim/task_rules.cc step_world (MODEL.md §1.4 steps 3-7)
    float reward = dense_reward(params_, w);
    const float cost = hazard_cost(params_, w);
    w.buttons_timer = w.buttons_timer > 0 ? w.buttons_timer - 1 : 0;
    bool done = false;
    const bool met = goal_met(params_, w);
    if (met) {
      reward += params_.reward_goal;
      // goal / correct button re-drawn on the World; buttons never move and the box stays where
      // Box2D put it, so the Box2D world needs no update
      if (!on_goal_met(params_, seed_, wi, w)) done = true;
    }
    w.steps += 1;
    if (w.steps >= params_.num_steps) done = true;

    // ---- observation (step 8), auto-reset
    float o[kObsDim];
    observe_world(params_, w, o);
    if (done) {
      if (out.terminal_obs)
        for (int f = 0; f < kObsDim; ++f) out.terminal_obs[static_cast<size_t>(f) * stride + i] = o[f];
      sim::reset_world(params_, seed_, wi, w.episode + 1, w);
      b2 = make_box2d(w);
      observe_world(params_, w, o);
    }
    for (int f = 0; f < kObsDim; ++f) out.obs[static_cast<size_t>(f) * stride + i] = o[f];
    out.reward[i] = reward;
    out.cost[i] = cost;
    out.done[i] = done ? 1 : 0;
    if (out.goal_met) out.goal_met[i] = met ? 1 : 0;
  }
}

}  // namespace ir2l::sim::reference
