// One MuJoCo Euler substep of the Point robot (MODEL.md §3.2), shared by the plain twin and the batch
// step. Generalized coordinates q = (x, y, yaw) of the body origin, v = (vx, vy, wz):
//   f = (F cos - b vx + m c w^2 cos,  F sin - b vy + m c w^2 sin,  tau - b_w w)
//   (M + h D) a = f,  v += h a,  q += h v
// with M = [[m, 0, -m c sin], [0, m, m c cos], [-m c sin, m c cos, I_o]] and D = diag(b, b, b_w).
// The 3x3 system is solved in closed form (Schur complement on the yaw row). Branch-free, so the
// batch step's lane loops vectorize.
#pragma once

#include "common/hd.h"
#include "sim/robot_model.h"

namespace ir2l::sim {

struct RobotControl {
  double thrust_n;  // F = gear * clamp(u0, ±limit), along body x through the origin
  double u_turn;    // u1, the servo's velocity command
};

IR2L_HD inline double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

// ctrl clipped to [-1, 1] (actuator_ctrlrange); a NaN control acts as 0
IR2L_HD inline RobotControl robot_control(const RobotModel& m, double u0, double u1) {
  u0 = clampd(u0 == u0 ? u0 : 0.0, -1.0, 1.0);
  u1 = clampd(u1 == u1 ? u1 : 0.0, -1.0, 1.0);
  return {m.thrust_gear * clampd(u0, -m.thrust_force_limit, m.thrust_force_limit), u1};
}

// The constant part of the 3x3 solve for one model: with `damped`, M + h D (the integrator),
// without it M alone (MuJoCo's forward-pass acceleration, used by the accelerometer).
struct RobotSystem {
  double p;          // m c
  double b, bw;      // slide and hinge damping
  double inv_a;      // 1 / (m [+ h b])
  double inv_schur;  // 1 / (I_o [+ h bw] - p^2 / a)
  double turn_gear, turn_kv, turn_limit;
};

IR2L_HD inline RobotSystem robot_system(const RobotModel& m, bool damped) {
  const double h = damped ? m.substep_s : 0.0;
  const double p = m.mass_kg * m.com_offset_m;
  const double a = m.mass_kg + h * m.slide_damping_ns_per_m;
  const double j = m.yaw_inertia_origin_kgm2 + h * m.hinge_damping_nms_per_rad;
  return {p,         m.slide_damping_ns_per_m, m.hinge_damping_nms_per_rad, 1.0 / a, 1.0 / (j - p * p / a), m.turn_gear,
          m.turn_kv, m.turn_force_limit};
}

// generalized acceleration for state (c, s, vx, vy, wz) = cos and sin of the yaw and velocities
struct RobotAccel {
  double ax, ay, alpha;
};

IR2L_HD inline RobotAccel robot_accel(const RobotSystem& sys, double thrust_n, double u_turn, double c, double s,
                                      double vx, double vy, double wz) {
  const double tau = sys.turn_gear * clampd(u_turn - sys.turn_kv * wz, -sys.turn_limit, sys.turn_limit);
  const double centripetal = sys.p * wz * wz;
  const double f1 = thrust_n * c - sys.b * vx + centripetal * c;
  const double f2 = thrust_n * s - sys.b * vy + centripetal * s;
  const double f3 = tau - sys.bw * wz;
  const double alpha = (f3 + sys.p * (s * f1 - c * f2) * sys.inv_a) * sys.inv_schur;
  return {(f1 + sys.p * s * alpha) * sys.inv_a, (f2 - sys.p * c * alpha) * sys.inv_a, alpha};
}

// advances (x, y, yaw, vx, vy, wz) by one substep; c, s are cos(yaw), sin(yaw) on entry
IR2L_HD inline void robot_substep(const RobotSystem& sys, double h, const RobotControl& u, double c, double s,
                                  double& x, double& y, double& yaw, double& vx, double& vy, double& wz) {
  const RobotAccel acc = robot_accel(sys, u.thrust_n, u.u_turn, c, s, vx, vy, wz);
  vx += h * acc.ax;
  vy += h * acc.ay;
  wz += h * acc.alpha;
  x += h * vx;
  y += h * vy;
  yaw += h * wz;
}

}  // namespace ir2l::sim
