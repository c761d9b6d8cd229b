// Coulomb floor friction on the box (step_box of sim/contacts.h): normal m g / 20 at its 20
// footprint corners, one substep, then the semi-implicit Euler position update. Shared by the CPU
// (contacts.cc wraps it) and the CUDA backend (sim/cuda/): IR2L_HD with internal linkage, no
// std::vector, no exceptions.
//
// step_box dispatches over four solvers of the same problem, cheapest first:
// 1) box_sticks: an exact stick test (the least-norm stopping impulses all within their friction
//    disks -> velocity 0);
// 2) box_slide: the all-sliding solution (every point at full friction opposite its slip) by damped
//    Newton passes on the box velocity, accepted once a pass changes no impulse by more than 1e-5 of
//    the clamp or leaves an optimality residual below 1e-4 of it;
// 3) box_pivot_any: the pivoting solution (one point at rest, the box turning about it, box_pivot),
//    solved exactly;
// 4) only if none of them exists or was found (the box stops, but not by the least-norm impulses):
//    box_gauss_seidel, sweeps over the 20 footprint points with each point's impulse opposing its
//    slip, clamped to mu m g h / 20, stopping once a sweep changes no impulse by more than 1e-5 of
//    the clamp.
// box_settle_and_move then zeroes a velocity below the rest thresholds and integrates the pose.
#pragma once

#include <algorithm>
#include <cmath>

#include "common/hd.h"
#include "sim/contact_math.h"
#include "sim/contacts.h"

namespace ir2l::sim::hd {
namespace {

constexpr int kBoxFrictionIterations = 8;
constexpr int kBoxSlideIterations = 12;  // Newton passes of step_box before Gauss-Seidel
constexpr float kBoxRestSpeed = 1e-4f;   // m/s: below it (after friction) the box velocity is 0
constexpr float kBoxRestSpin = 1e-3f;    // rad/s
constexpr float kPi = 3.14159265358979f;

// One substep's floor-friction problem of the box, in the box frame (the footprint points are
// constant there). The footprint stays in step_box's own arrays: the solvers are inlined into
// step_box, and with the arrays inside this struct GCC no longer keeps its scalars in registers
// and contracts one product of box_slide differently (-march=native, FMA): the results would
// change in the last bit.
struct BoxFriction {
  float m, inertia, m_inv, i_inv;  // mass, yaw inertia and their inverses
  float cap, cap2;                 // a footprint point's friction clamp mu m g h / 20, and its square
  // a pass or sweep whose largest impulse change is below sqrt(tol2) is converged to round-off (the
  // sweeps contract by ~1e-2 each, so what is left changes the velocity by ~1e-9 m/s)
  float tol2;
  const float *px, *py;  // the 20 footprint corners (box_footprint)
  float sum_r2;          // sum of their |r|^2
};

// the 20 footprint corners in the box frame: the central square's four, then each column's four
IR2L_HD void box_footprint(const BoxModel& box_model, float px[20], float py[20]) {
  const float h = box_model.half_size_m, o = box_model.column_offset_m, ch = box_model.column_half_size_m;
  const float sx[4] = {1.0f, -1.0f, -1.0f, 1.0f}, sy[4] = {1.0f, 1.0f, -1.0f, -1.0f};
  for (int k = 0; k < 4; ++k) {
    px[k] = sx[k] * h;
    py[k] = sy[k] * h;
  }
  for (int q = 0; q < 4; ++q) {
    for (int k = 0; k < 4; ++k) {
      px[4 + 4 * q + k] = sx[q] * o + sx[k] * ch;
      py[4 + 4 * q + k] = sy[q] * o + sy[k] * ch;
    }
  }
}

// the constants of one substep of length h_s over the footprint (px, py)
IR2L_HD BoxFriction box_friction(const BoxModel& box_model, float gravity_m_s2, float h_s, const float* px,
                                 const float* py) {
  BoxFriction fr;
  fr.m = f32(box_model.mass_kg);
  fr.inertia = f32(box_model.yaw_inertia_kgm2);
  fr.m_inv = 1.0f / f32(box_model.mass_kg);
  fr.i_inv = 1.0f / f32(box_model.yaw_inertia_kgm2);
  fr.cap = f32(box_model.floor_friction) * f32(box_model.mass_kg) * gravity_m_s2 / 20.0f * h_s;
  fr.cap2 = fr.cap * fr.cap;
  fr.tol2 = (1e-5f * fr.cap) * (1e-5f * fr.cap);
  fr.px = px;
  fr.py = py;
  float sum_r2 = 0.0f;
  for (int i = 0; i < 20; ++i) sum_r2 += px[i] * px[i] + py[i] * py[i];
  fr.sum_r2 = sum_r2;
  return fr;
}

// 1) Sticking: the least-norm distribution of the impulse that stops the box, P_i =
//    -m v / 20 - (I w / sum |r|^2) perp(r_i) (the footprint is centred), within every point's
//    friction disk -> Coulomb allows stopping: the box is at rest exactly.
IR2L_HD bool box_sticks(const BoxFriction& fr, float vx, float vy, float w) {
  const float m = fr.m, inertia = fr.inertia, cap2 = fr.cap2, sum_r2 = fr.sum_r2;
  const float* px = fr.px;
  const float* py = fr.py;
  const float lx = -m * vx / 20.0f, ly = -m * vy / 20.0f, beta = -inertia * w / sum_r2;
  bool stick = true;
  for (int i = 0; i < 20; ++i) {  // branch-free (g++ 12 still compiles it scalar)
    const float qx = lx - beta * py[i], qy = ly + beta * px[i];
    stick = stick & (qx * qx + qy * qy <= cap2);
  }
  return stick;
}

// 2) Sliding, from the box-frame velocity (vx0, vy0, w0); (vx, vy, w) start there. Warm start:
//    every footprint point at full friction opposite its slip, computed in one pass. When no point
//    sticks, the exact Coulomb (maximum-dissipation) impulses minimise the smooth strictly convex
//    f(v) = |v - v0|^2_M / 2 + sum_i cap |slip_i(v)|, the same fixed point the Gauss-Seidel
//    converges to; its gradient is M (v - v0) - S(v) with S(v) the generalized impulse of those
//    full-friction impulses, its Hessian M + sum_i cap / |slip_i| u_i u_i^T (u_i = J_i^T of the
//    unit vector across the slip). So each pass takes a Newton step on v (a 3x3 solve) from the
//    same sums, halved while it raises f (near a slowly slipping point); it converges
//    quadratically (2-6 passes). The result is v0 + M^-1 S(v) of the last pass (impulses and
//    velocity consistent), accepted once a pass changes no impulse by more than the Gauss-Seidel's
//    tolerance or the residual S - M (v - v0) is below 1e-4 of a point's clamp (float round-off
//    can keep a slowly slipping point's direction from settling to 1e-5). Returns whether it was
//    accepted; else (vx, vy, w) is where the passes stopped and *slowest the footprint point
//    slipping slowest in the last pass (the likely pivot).
IR2L_HD bool box_slide(const BoxFriction& fr, float vx0, float vy0, float w0, float& vx, float& vy, float& w,
                       int* slowest_out) {
  const float m = fr.m, inertia = fr.inertia, m_inv = fr.m_inv, i_inv = fr.i_inv, cap = fr.cap, tol2 = fr.tol2;
  const float* px = fr.px;
  const float* py = fr.py;
  float acc_x[20] = {}, acc_y[20] = {};
  bool converged = false;
  const float inv_mean_r2 = 20.0f / fr.sum_r2, res_tol2 = (1e-4f * cap) * (1e-4f * cap);
  // f at the last iterate a Newton step started from, and that iterate: a step that raises f
  // overshot (a point slipping slowly flips its direction: f has a kink there) and is halved
  float f_prev = 3.0e38f, ux = vx, uy = vy, uw = w;
  bool comparable = false;  // acc_x/acc_y hold the impulses of that iterate
  int slowest = 0;          // the footprint point slipping slowest in the last pass: the likely pivot
  for (int it = 0; it < kBoxSlideIterations; ++it) {
    float sx = 0.0f, sy = 0.0f, st = 0.0f, change2 = 0.0f, min_speed2 = 3.0e38f, slip_sum = 0.0f;
    float hxx = 0.0f, hxy = 0.0f, hxt = 0.0f, hyy = 0.0f, hyt = 0.0f, htt = 0.0f;
    // branch-free over the points, compiled scalar (g++ 12 -O3 -march=native: "control flow in
    // loop"); vectorized, it was no faster (11 horizontal sums for 20 points, bench/sim/README.md)
    for (int i = 0; i < 20; ++i) {
      const float pvx = vx - w * py[i], pvy = vy + w * px[i];
      const float speed2 = pvx * pvx + pvy * pvy;
      slowest = speed2 < min_speed2 ? i : slowest;
      min_speed2 = std::min(min_speed2, speed2);
      // a point that does not slip gets no impulse here (its disk is for the Gauss-Seidel)
      const float inv_speed = speed2 > 1e-20f ? 1.0f / std::sqrt(speed2) : 0.0f;
      slip_sum += speed2 * inv_speed;
      const float dx = pvx * inv_speed, dy = pvy * inv_speed;
      const float nx = -cap * dx, ny = -cap * dy;
      const float ix = comparable ? nx - acc_x[i] : cap, iy = comparable ? ny - acc_y[i] : 0.0f;
      change2 = std::max(change2, ix * ix + iy * iy);
      acc_x[i] = nx;
      acc_y[i] = ny;
      sx += nx;
      sy += ny;
      st += px[i] * ny - py[i] * nx;
      const float c = cap * inv_speed, u0 = -dy, u1 = dx, u2 = px[i] * dx + py[i] * dy;
      hxx += c * u0 * u0;
      hxy += c * u0 * u1;
      hxt += c * u0 * u2;
      hyy += c * u1 * u1;
      hyt += c * u1 * u2;
      htt += c * u2 * u2;
    }
    const float ex = vx - vx0, ey = vy - vy0, ew = w - w0;
    const float fval = 0.5f * (m * (ex * ex + ey * ey) + inertia * ew * ew) + cap * slip_sum;
    if (fval > f_prev * (1.0f + 1e-6f)) {  // overshot: back to half the step
      vx = 0.5f * (vx + ux);
      vy = 0.5f * (vy + uy);
      w = 0.5f * (w + uw);
      comparable = false;
      continue;
    }
    // the optimality residual S - M (v - v0) (torque over the footprint's rms radius)
    const float r0 = sx - m * ex, r1 = sy - m * ey, r2 = st - inertia * ew;
    const float res2 = r0 * r0 + r1 * r1 + r2 * r2 * inv_mean_r2;
    if (change2 <= tol2 || res2 <= res_tol2) {
      vx = vx0 + sx * m_inv;
      vy = vy0 + sy * m_inv;
      w = w0 + st * i_inv;
      converged = min_speed2 > 1e-20f;  // else that point may stick: Gauss-Seidel decides
      break;
    }
    f_prev = fval;
    ux = vx;
    uy = vy;
    uw = w;
    comparable = true;
    // Newton step: H dv = S - M (v - v0) (3x3 by cofactors; its precision only sets the
    // convergence rate, the accepted point is checked on the impulses and the residual)
    const float a00 = m + hxx, a01 = hxy, a02 = hxt, a11 = m + hyy, a12 = hyt, a22 = inertia + htt;
    const float c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22, c02 = a01 * a12 - a02 * a11;
    const float c11 = a00 * a22 - a02 * a02, c12 = a01 * a02 - a00 * a12, c22 = a00 * a11 - a01 * a01;
    const float inv_det = 1.0f / (a00 * c00 + a01 * c01 + a02 * c02);
    vx += (c00 * r0 + c01 * r1 + c02 * r2) * inv_det;
    vy += (c01 * r0 + c11 * r1 + c12 * r2) * inv_det;
    w += (c02 * r0 + c12 * r1 + c22 * r2) * inv_det;
  }
  *slowest_out = slowest;
  return converged;
}

// The box's floor-friction minimiser when footprint point j does not slip (a pivot). Then the box
// turns about r_j: v(omega) = omega (y_j, -x_j, 1), every other point slips along sign(omega)
// perp(r_i - r_j) and gets the full impulse -cap times its unit vector, and the optimality condition
// M (v - v0) = sum_{i != j} J_i^T P_i + J_j^T P_j is linear in (omega, P_j):
//   omega = (I w0 + m (y_j vx0 - x_j vy0) + s B) / (I + m |r_j|^2),  s = sign(omega),
// with B the moment about r_j of the other points' impulses for s = +1 (B < 0: they brake). The
// minimiser is unique (f is strictly convex), so a solution whose sign agrees and whose P_j lies in
// point j's friction disk is the exact one; returns false (v untouched) when there is none about j.
IR2L_HD bool box_pivot(const float* px, const float* py, float m, float inertia, float cap, int j, float vx0, float vy0,
                       float w0, float& vx, float& vy, float& w) {
  const float xj = px[j], yj = py[j];
  float sx = 0.0f, sy = 0.0f, st = 0.0f;  // sum of J_i^T P_i over i != j, for omega > 0
  for (int i = 0; i < 20; ++i) {
    if (i == j) continue;
    const float dx = yj - py[i], dy = px[i] - xj;  // perp(r_i - r_j): the slip direction for omega > 0
    const float d2 = dx * dx + dy * dy;
    if (d2 <= 1e-12f) return false;  // coincident points: not a single pivot
    const float k = -cap / std::sqrt(d2);
    const float nx = k * dx, ny = k * dy;
    sx += nx;
    sy += ny;
    st += px[i] * ny - py[i] * nx;
  }
  const float a = inertia * w0 + m * (yj * vx0 - xj * vy0);
  const float b = st + yj * sx - xj * sy;
  const float sign = a >= 0.0f ? 1.0f : -1.0f;  // b < 0, so only this sign can agree
  const float omega = (a + sign * b) / (inertia + m * (xj * xj + yj * yj));
  if (!(omega * sign > 0.0f)) return false;  // the braking moment wins: no turn about r_j
  const float nvx = omega * yj, nvy = -omega * xj;
  const float lx = m * (nvx - vx0) - sign * sx, ly = m * (nvy - vy0) - sign * sy;  // P_j
  if (lx * lx + ly * ly > cap * cap * (1.0f + 1e-4f)) return false;                // point j would slip
  vx = nvx;
  vy = nvy;
  w = omega;
  return true;
}

// 3) Pivoting: the minimiser has one point at zero slip (the box turns about it), solved exactly
//    (box_pivot); first about the slowest point of the last Newton pass, the likely pivot. Returns
//    whether some point works (v set), else leaves v untouched.
IR2L_HD bool box_pivot_any(const BoxFriction& fr, int slowest, float vx0, float vy0, float w0, float& vx, float& vy,
                           float& w) {
  bool converged = false;
  for (int k = 0; k < 20 && !converged; ++k) {
    converged = box_pivot(fr.px, fr.py, fr.m, fr.inertia, fr.cap, (slowest + k) % 20, vx0, vy0, w0, vx, vy, w);
  }
  return converged;
}

// 4) Gauss-Seidel from zero impulses, (vx, vy, w) starting at the box-frame velocity: sweeps over
//    the 20 footprint points, each point's impulse opposing its slip, clamped to the friction disk.
IR2L_HD void box_gauss_seidel(const BoxFriction& fr, float& vx, float& vy, float& w) {
  const float m_inv = fr.m_inv, i_inv = fr.i_inv, cap = fr.cap, cap2 = fr.cap2, tol2 = fr.tol2;
  const float* px = fr.px;
  const float* py = fr.py;
  float acc_x[20] = {}, acc_y[20] = {};
  for (int it = 0; it < kBoxFrictionIterations; ++it) {
    float change2 = 0.0f;
    // symmetric Gauss-Seidel: alternate the sweep direction to avoid an ordering bias
    for (int j = 0; j < 20; ++j) {
      const int i = (it & 1) ? 19 - j : j;
      const float rx = px[i], ry = py[i];
      const float pvx = vx - w * ry, pvy = vy + w * rx;
      const float speed2 = pvx * pvx + pvy * pvy;
      if (speed2 <= 1e-20f) continue;
      // impulse that zeroes the slip along its direction d = pv/|pv|:
      //   lam d = |pv| / (1/m + (r x d)^2 / I) d = pv |pv|^2 / (|pv|^2 / m + (r x pv)^2 / I)
      const float rxp = rx * pvy - ry * pvx;
      const float k = speed2 / (m_inv * speed2 + i_inv * (rxp * rxp));
      float nx = acc_x[i] - k * pvx, ny = acc_y[i] - k * pvy;
      const float mag2 = nx * nx + ny * ny;
      if (mag2 > cap2) {
        const float scale = cap / std::sqrt(mag2);
        nx *= scale;
        ny *= scale;
      }
      const float ix = nx - acc_x[i], iy = ny - acc_y[i];
      change2 = std::max(change2, ix * ix + iy * iy);
      acc_x[i] = nx;
      acc_y[i] = ny;
      vx += ix * m_inv;
      vy += iy * m_inv;
      w += (rx * iy - ry * ix) * i_inv;
    }
    if (change2 <= tol2) break;  // converged: further sweeps change nothing (beyond round-off)
  }
}

// Velocities below the rest thresholds become 0; back to the world frame (co, s: cos and sin of the
// box yaw), then the semi-implicit Euler position update.
IR2L_HD void box_settle_and_move(float co, float s, float vx, float vy, float w, BoxBody& box, float h_s) {
  if (vx * vx + vy * vy < kBoxRestSpeed * kBoxRestSpeed) vx = vy = 0.0f;
  if (std::fabs(w) < kBoxRestSpin) w = 0.0f;
  box.vx = co * vx - s * vy;
  box.vy = s * vx + co * vy;
  box.wz = w;
  box.x += h_s * box.vx;
  box.y += h_s * box.vy;
  box.yaw += h_s * box.wz;
  if (box.yaw > kPi) box.yaw -= 2.0f * kPi;
  if (box.yaw < -kPi) box.yaw += 2.0f * kPi;
}

IR2L_HD void step_box(const BoxModel& box_model, float gravity_m_s2, BoxBody& box, float h_s) {
  if (box_at_rest(box)) return;
  float px[20], py[20];
  box_footprint(box_model, px, py);
  const BoxFriction fr = box_friction(box_model, gravity_m_s2, h_s, px, py);
  // velocity in the box frame (the footprint points are constant there); one sin/cos per call
  const float co = std::cos(box.yaw), s = std::sin(box.yaw);
  const float vx0 = co * box.vx + s * box.vy, vy0 = -s * box.vx + co * box.vy, w0 = box.wz;
  if (box_sticks(fr, vx0, vy0, w0)) {
    box.vx = box.vy = box.wz = 0.0f;
    return;
  }
  float vx = vx0, vy = vy0, w = w0;
  int slowest = 0;
  if (!box_slide(fr, vx0, vy0, w0, vx, vy, w, &slowest) && !box_pivot_any(fr, slowest, vx0, vy0, w0, vx, vy, w)) {
    vx = vx0;  // restart from zero impulses: exactly the Gauss-Seidel of a cold start
    vy = vy0;
    w = w0;
    box_gauss_seidel(fr, vx, vy, w);
  }
  box_settle_and_move(co, s, vx, vy, w, box, h_s);
}

}  // namespace
}  // namespace ir2l::sim::hd
