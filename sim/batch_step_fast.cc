// The fast step: worlds in blocks of kBlock lanes, structure-of-arrays, every lane loop written so
// that GCC vectorizes it across worlds (-O3 -march=native: AVX-512). Free robot motion, rewards,
// costs and the observation run in lanes; the rare per-world events (contacts, goal met, episode
// end) drop to the scalar rules of task_rules.h, the same code the plain twin runs.
#include <omp.h>

#include <cmath>
#include <cstdint>

#include "sim/batch_env.h"
#include "sim/layout.h"
#include "sim/lidar.h"
#include "sim/robot_dynamics.h"
#include "sim/simd_math.h"
#include "sim/step_block.h"
#include "sim/task_rules.h"

namespace ir2l::sim {

using namespace step_block;

void BatchEnv::step_fast(const float* actions, const StepOutput& out) {
  const TaskParams& p = params_;
  const RobotModel m = p.robot_model;  // a local copy: loop-invariant for the vectorizer
  WorldState& st = state_;
  const int n = st.num_worlds;
  const int stride = st.stride;
  const auto ustride = static_cast<size_t>(stride);
  const int blocks = stride / B;
  const int threads = options_.num_threads > 0 ? options_.num_threads : omp_get_max_threads();
  const double h = m.substep_s;
  const RobotSystem integrator = robot_system(m, true);
  const RobotSystem forward = robot_system(m, false);
  const float near_button = robot_near_button_m(p);
  const int num_buttons = p.buttons_num;
  const float reward_distance = p.reward_distance, reward_box_dist = p.reward_box_dist;
  const float reward_box_goal = p.reward_box_goal, goal_size = p.goal_size_m, push_gate = p.push_gate_m;
  const float hazard_size = p.hazards_size_m;
  const int num_steps = p.num_steps;
  // streaming stores need 64-byte aligned rows
  const bool stream = reinterpret_cast<uintptr_t>(out.obs) % 64 == 0;

#pragma omp parallel for schedule(static) num_threads(threads)
  for (int blk = 0; blk < blocks; ++blk) {
    Scratch sc;
    const int w0 = blk * B;
    // a block touches ~40 state arrays, too many streams for the hardware prefetcher: fetch the
    // next block's lines while this one computes
    if (blk + 1 < blocks) prefetch_block(st, (blk + 1) * B);
    double* __restrict x = at(st.x, w0);
    double* __restrict y = at(st.y, w0);
    double* __restrict yaw = at(st.yaw, w0);
    double* __restrict vx = at(st.vx, w0);
    double* __restrict vy = at(st.vy, w0);
    double* __restrict wz = at(st.wz, w0);
    float* __restrict box_x = at(st.box_x, w0);
    float* __restrict box_y = at(st.box_y, w0);
    float* __restrict box_vx = at(st.box_vx, w0);
    float* __restrict box_vy = at(st.box_vy, w0);
    float* __restrict box_wz = at(st.box_wz, w0);
    // this block's buttons and hazards: object k's lanes at + k * B
    const float* button_x = st.button_x.data() + st.button_index(0, w0);
    const float* button_y = st.button_y.data() + st.button_index(0, w0);
    const float* hazard_x = st.hazard_x.data() + st.hazard_index(0, w0);
    const float* hazard_y = st.hazard_y.data() + st.hazard_index(0, w0);

    // controls: clipped, NaN -> 0, padding lanes idle
#pragma omp simd
    for (int i = 0; i < B; ++i) {
      const bool real = w0 + i < n;
      float u0 = actions[static_cast<size_t>(w0 + i)];
      float u1 = actions[ustride + static_cast<size_t>(w0 + i)];
      u0 = (real && u0 == u0) ? u0 : 0.0f;
      u1 = (real && u1 == u1) ? u1 : 0.0f;
      const RobotControl ctrl = robot_control(m, u0, u1);
      sc.thrust[i] = ctrl.thrust_n;
      sc.turn[i] = ctrl.u_turn;
      sincos_poly(yaw[i], sc.s[i], sc.c[i]);
      sc.contact_dvx[i] = 0;
      sc.contact_dvy[i] = 0;
    }

    for (int sub = 0; sub < m.substeps; ++sub) {
      // free motion (MODEL.md §3.2); cos / sin follow the yaw by exact small-angle rotation
#pragma omp simd
      for (int i = 0; i < B; ++i) {
        const RobotAccel acc = robot_accel(integrator, sc.thrust[i], sc.turn[i], sc.c[i], sc.s[i], vx[i], vy[i], wz[i]);
        vx[i] += h * acc.ax;
        vy[i] += h * acc.ay;
        wz[i] += h * acc.alpha;
        x[i] += h * vx[i];
        y[i] += h * vy[i];
        const double d = h * wz[i];
        yaw[i] += d;
        const double d2 = d * d;
        const double cd = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0)));
        const double sd = d * (1.0 + d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0))));
        const double c = sc.c[i] * cd - sc.s[i] * sd;
        const double s = sc.s[i] * cd + sc.c[i] * sd;
        sc.c[i] = c;
        sc.s[i] = s;
      }
      // contact pass: a lane test a little looser than contact_pass_needed, then the scalar rules
      int32_t flag[B];
      float fx[B], fy[B];
      constexpr float kNearBox2 = (kRobotNearBoxM + 0.01f) * (kRobotNearBoxM + 0.01f);
      const float near_button2 = (near_button + 0.01f) * (near_button + 0.01f);
#pragma omp simd
      for (int i = 0; i < B; ++i) {
        fx[i] = static_cast<float>(x[i]);
        fy[i] = static_cast<float>(y[i]);
        const float bx = box_x[i] - fx[i], by = box_y[i] - fy[i];
        int32_t f = (box_vx[i] != 0) | (box_vy[i] != 0) | (box_wz[i] != 0);
        f |= bx * bx + by * by < kNearBox2;
        flag[i] = f;
      }
      for (int b = 0; b < num_buttons; ++b) {
        const float* bxs = button_x + b * B;
        const float* bys = button_y + b * B;
#pragma omp simd
        for (int i = 0; i < B; ++i) {
          const float dx = bxs[i] - fx[i], dy = bys[i] - fy[i];
          flag[i] |= dx * dx + dy * dy < near_button2;
        }
      }
      int32_t any_flag = 0;
#pragma omp simd reduction(| : any_flag)
      for (int i = 0; i < B; ++i) any_flag |= flag[i];
      if (!any_flag) {
        for (int i = 0; i < B; ++i) sc.contact_dvx[i] = sc.contact_dvy[i] = 0;
        continue;
      }
      for (int i = 0; i < B; ++i) {
        sc.contact_dvx[i] = 0;
        sc.contact_dvy[i] = 0;
        if (!flag[i]) continue;
        const int w = w0 + i;
        BoxBody box{box_x[i], box_y[i], st.box_yaw[static_cast<size_t>(w)], box_vx[i], box_vy[i], box_wz[i]};
        Vec2 buttons[kMaxButtons];
        for (int b = 0; b < p.buttons_num; ++b) buttons[b] = {button_x[b * B + i], button_y[b * B + i]};
        const double yaw_before = yaw[i];
        ContactResult contact;
        contact_substep(p, x[i], y[i], yaw[i], vx[i], vy[i], wz[i], box, buttons, &contact);
        box_x[i] = box.x;
        box_y[i] = box.y;
        st.box_yaw[static_cast<size_t>(w)] = box.yaw;
        box_vx[i] = box.vx;
        box_vy[i] = box.vy;
        box_wz[i] = box.wz;
        sc.contact_dvx[i] = contact.dvx;
        sc.contact_dvy[i] = contact.dvy;
        if (yaw[i] != yaw_before) sincos_poly(yaw[i], sc.s[i], sc.c[i]);
      }
    }

    // accelerometer (forward-pass acceleration at the final state + contact impulses / h)
    float* __restrict acc_fwd = at(st.acc_fwd, w0);
    float* __restrict acc_left = at(st.acc_left, w0);
#pragma omp simd
    for (int i = 0; i < B; ++i) {
      const RobotAccel acc = robot_accel(forward, sc.thrust[i], sc.turn[i], sc.c[i], sc.s[i], vx[i], vy[i], wz[i]);
      const double ax = acc.ax + static_cast<double>(sc.contact_dvx[i]) / h;
      const double ay = acc.ay + static_cast<double>(sc.contact_dvy[i]) / h;
      acc_fwd[i] = static_cast<float>(sc.c[i] * ax + sc.s[i] * ay);
      acc_left[i] = static_cast<float>(-sc.s[i] * ax + sc.c[i] * ay);
    }

    // rewards, costs, goal tests (MODEL.md §1.4-§1.6)
    float rx[B], ry[B], cf[B], sf[B];
#pragma omp simd
    for (int i = 0; i < B; ++i) {
      rx[i] = static_cast<float>(x[i]);
      ry[i] = static_cast<float>(y[i]);
      cf[i] = static_cast<float>(sc.c[i]);
      sf[i] = static_cast<float>(sc.s[i]);
    }
    float* __restrict last_goal = at(st.last_dist_goal, w0);
    float* __restrict last_box = at(st.last_dist_box, w0);
    float* __restrict last_box_goal = at(st.last_box_goal, w0);
    const float* goal_x = at(st.goal_x, w0);
    const float* goal_y = at(st.goal_y, w0);
    int32_t* __restrict goal_button = at(st.goal_button, w0);
    const float clip = p.reward_clip;
    if (p.task == Task::goal) {
#pragma omp simd
      for (int i = 0; i < B; ++i) {
        const float dx = rx[i] - goal_x[i], dy = ry[i] - goal_y[i];
        const float d = std::sqrt(dx * dx + dy * dy);
        float r = (last_goal[i] - d) * reward_distance;
        last_goal[i] = d;
        r = (r < clip && r > -clip) ? r : (r > 0 ? clip : -clip);
        sc.reward[i] = r;
        sc.goal_met[i] = d <= goal_size;
      }
    } else if (p.task == Task::buttons) {
      float tx[B], ty[B];
      select_button(tx, ty, button_x, button_y, goal_button, num_buttons);
#pragma omp simd
      for (int i = 0; i < B; ++i) {
        const float dx = rx[i] - tx[i], dy = ry[i] - ty[i];
        const float d = std::sqrt(dx * dx + dy * dy);
        float r = (last_goal[i] - d) * reward_distance;
        last_goal[i] = d;
        r = (r < clip && r > -clip) ? r : (r > 0 ? clip : -clip);
        sc.reward[i] = r;
        // candidates only: the exact press test runs in scalar below
        sc.goal_met[i] = d < near_button;
      }
    } else {
      const float dz_rb = p.quirks.push_distances_3d ? 0.1f - p.box_model.centre_height_m : 0.0f;
      const float dz_bg = p.quirks.push_distances_3d ? p.box_model.centre_height_m - 0.16f : 0.0f;
#pragma omp simd
      for (int i = 0; i < B; ++i) {
        const float dx = rx[i] - box_x[i], dy = ry[i] - box_y[i];
        const float d_box = std::sqrt(dx * dx + dy * dy + dz_rb * dz_rb);
        const float gate = last_box[i] > push_gate ? 1.0f : 0.0f;
        float r = (last_box[i] - d_box) * reward_box_dist * gate;
        last_box[i] = d_box;
        const float gx = box_x[i] - goal_x[i], gy = box_y[i] - goal_y[i];
        const float d_goal = std::sqrt(gx * gx + gy * gy + dz_bg * dz_bg);
        r += (last_box_goal[i] - d_goal) * reward_box_goal;
        last_box_goal[i] = d_goal;
        r = (r < clip && r > -clip) ? r : (r > 0 ? clip : -clip);
        sc.reward[i] = r;
        sc.goal_met[i] = d_goal <= goal_size;
      }
    }
    // hazard cost: some hazard centre strictly closer than hazards_size (MODEL.md §1.5)
#pragma omp simd
    for (int i = 0; i < B; ++i) sc.cost[i] = 0.0f;
    for (int k = 0; k < p.hazards_num; ++k) {
      const float* hx = hazard_x + k * B;
      const float* hy = hazard_y + k * B;
#pragma omp simd
      for (int i = 0; i < B; ++i) {
        const float dx = rx[i] - hx[i], dy = ry[i] - hy[i];
        sc.cost[i] = std::sqrt(dx * dx + dy * dy) < hazard_size ? 1.0f : sc.cost[i];
      }
    }
    int32_t* __restrict timer = at(st.buttons_timer, w0);
    int32_t* __restrict steps = at(st.steps, w0);
    int32_t done[B];
#pragma omp simd
    for (int i = 0; i < B; ++i) {
      timer[i] = timer[i] > 0 ? timer[i] - 1 : 0;
      steps[i] += 1;
      done[i] = steps[i] >= num_steps;
    }

    // rare events, per world: goal met, episode end
    for (int i = 0; i < B; ++i) {
      const int w = w0 + i;
      if (w >= n) break;
      if (sc.goal_met[i]) {
        World world = load_world(st, w);
        if (p.task == Task::buttons) sc.goal_met[i] = goal_met(p, world);
        if (sc.goal_met[i]) {
          sc.reward[i] += p.reward_goal;
          if (!on_goal_met(p, seed_, options_.first_world + w, world)) done[i] = 1;
          store_world(world, st, w);
        }
      }
    }

    // observation (MODEL.md §2), feature-major straight into the caller's buffer
    for (int pass = 0; pass < 2; ++pass) {
      // pass 0: the observation of this step; pass 1 (only if some world ended): after the reset
      float* obs = out.obs + static_cast<size_t>(w0);
      if (pass == 1) {
        bool any = false;
        for (int i = 0; i < B; ++i) any |= (w0 + i < n) && done[i];
        if (!any) break;
        for (int i = 0; i < B; ++i) {
          const int w = w0 + i;
          if (w >= n || !done[i]) continue;
          if (out.terminal_obs)
            for (int f = 0; f < kObsDim; ++f)
              out.terminal_obs[static_cast<size_t>(f) * ustride + static_cast<size_t>(w)] =
                  out.obs[static_cast<size_t>(f) * ustride + static_cast<size_t>(w)];
          World world;
          sim::reset_world(params_, seed_, options_.first_world + w, st.episode[static_cast<size_t>(w)] + 1, world);
          store_world(world, st, w);
          float o[kObsDim];
          observe_world(p, world, o);
          for (int f = 0; f < kObsDim; ++f) out.obs[static_cast<size_t>(f) * ustride + static_cast<size_t>(w)] = o[f];
        }
        break;
      }
      const float g = static_cast<float>(m.gravity_m_s2);
      const float mag = static_cast<float>(m.magnetic_y);
      float sensors[12][B];  // accelerometer, gyro, magnetometer, velocimeter
#pragma omp simd
      for (int i = 0; i < B; ++i) {
        sensors[0][i] = acc_fwd[i];
        sensors[1][i] = acc_left[i];
        sensors[2][i] = g;
        sensors[3][i] = 0.0f;
        sensors[4][i] = 0.0f;
        sensors[5][i] = static_cast<float>(wz[i]);
        sensors[6][i] = sf[i] * mag;
        sensors[7][i] = cf[i] * mag;
        sensors[8][i] = 0.0f;
        sensors[9][i] = static_cast<float>(sc.c[i] * vx[i] + sc.s[i] * vy[i]);
        sensors[10][i] = static_cast<float>(-sc.s[i] * vx[i] + sc.c[i] * vy[i]);
        sensors[11][i] = 0.0f;
      }
      constexpr int kSensorRow[12] = {kObsAccelerometer, kObsAccelerometer + 1, kObsAccelerometer + 2,
                                      kObsGyro,          kObsGyro + 1,          kObsGyro + 2,
                                      kObsMagnetometer,  kObsMagnetometer + 1,  kObsMagnetometer + 2,
                                      kObsVelocimeter,   kObsVelocimeter + 1,   kObsVelocimeter + 2};
      for (int r = 0; r < 12; ++r) put_row(obs + static_cast<size_t>(kSensorRow[r]) * ustride, sensors[r], stream);
      // box lidar
      zero_bins(sc.bins);
      ego(sc, box_x, box_y, rx, ry, cf, sf);
      lidar_target(sc, p.goal_lidar_max_m, p.lidar_alias);
      store_bins(sc, obs, kObsBoxLidar, ustride, stream);
      // correct-button lidar and buttons lidar (blanked while the timer runs)
      float tx[B], ty[B];
      zero_bins(sc.bins);
      if (p.buttons_num > 0) {
        select_button(tx, ty, button_x, button_y, goal_button, num_buttons);
        ego(sc, tx, ty, rx, ry, cf, sf);
        lidar_target(sc, p.goal_lidar_max_m, p.lidar_alias);
      }
      store_bins(sc, obs, kObsButtonGoalLidar, ustride, stream);
      zero_bins(sc.bins);
      for (int b = 0; b < p.buttons_num; ++b) {
        ego(sc, button_x + b * B, button_y + b * B, rx, ry, cf, sf);
        lidar_target(sc, p.goal_lidar_max_m, p.lidar_alias);
      }
      for (int b = 0; b < kLidarBins; ++b)
#pragma omp simd
        for (int i = 0; i < B; ++i) sc.bins[b][i] = timer[i] == 0 ? sc.bins[b][i] : 0.0f;
      store_bins(sc, obs, kObsButtonsLidar, ustride, stream);
      // goal lidar: the goal, or the origin / correct button in Task Buttons
      zero_bins(sc.bins);
      if (p.task == Task::buttons) {
        if (p.quirks.button_goal_lidar_origin) {
#pragma omp simd
          for (int i = 0; i < B; ++i) tx[i] = ty[i] = 0.0f;
        }
        ego(sc, tx, ty, rx, ry, cf, sf);
      } else {
        ego(sc, goal_x, goal_y, rx, ry, cf, sf);
      }
      lidar_target(sc, p.goal_lidar_max_m, p.lidar_alias);
      store_bins(sc, obs, kObsGoalLidar, ustride, stream);
      // hazards lidar: short range, so most (world, hazard) pairs are out of range; only the
      // pairs in range are binned, per world
      static_assert(B == kLidarBins, "world_bins is [world][bin]; zero_bins takes [bin][world]");
      float world_bins[B][kLidarBins];
      zero_bins(world_bins);
      for (int k = 0; k < p.hazards_num; ++k) {
        ego(sc, hazard_x + k * B, hazard_y + k * B, rx, ry, cf, sf);
        sparse_lidar_target(sc, world_bins, p.hazard_lidar_max_m, p.lidar_alias);
      }
      for (int b = 0; b < kLidarBins; ++b) {
        float row[B];
        for (int i = 0; i < B; ++i) row[i] = world_bins[i][b];
        put_row(obs + static_cast<size_t>(kObsHazardsLidar + b) * ustride, row, stream);
      }
    }

    for (int i = 0; i < B; ++i) {
      const auto w = static_cast<size_t>(w0 + i);
      if (w0 + i >= n) break;
      out.reward[w] = sc.reward[i];
      out.cost[w] = sc.cost[i];
      out.done[w] = done[i] ? 1 : 0;
      if (out.goal_met) out.goal_met[w] = sc.goal_met[i] ? 1 : 0;
    }
#if defined(__AVX512F__) && !defined(IR2L_FORCE_SCALAR)
    if (stream) _mm_sfence();  // order this block's streaming stores before the team's barrier
#endif
  }
}

}  // namespace ir2l::sim
