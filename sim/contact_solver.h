// The contact solver of sim/contacts.h (resolve_contacts), shared by the CPU (contacts.cc wraps it)
// and the CUDA backend (sim/cuda/): IR2L_HD with internal linkage, no std::vector, no exceptions.
//
// Model:
// * the robot is a rigid body in generalized coordinates of its body origin (x, y, yaw); its mass
//   matrix about the origin is M = [[m, 0, -m c s], [0, m, m c co], [-m c s, m c co, I_o]] (MODEL.md
//   §3.1, no damping terms); an impulse P at world point p changes its velocity by M^-1 (P, (p - o) x P);
// * the box is a planar rigid body about its centre (= COM);
// * buttons are static circles.
// The contact points come from the narrow phase (narrow_phase.h). Solver: sequential impulses
// (restitution 0, accumulated normal impulse >= 0, Coulomb friction mu = 1 on the accumulated normal
// impulse), kVelocityIterations passes, on the contact-space Delassus matrix for up to 6 contacts,
// stopping early at an exact fixed point (a pass that changes nothing); then a translation-only
// positional correction of (depth - slop) split by inverse mass, iterated kPositionIterations times
// with depths updated by the displacements already applied. A robot-box contact that pushes the box
// into a button gets shock propagation (box frozen in an extra pass).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "common/hd.h"
#include "sim/contact_math.h"
#include "sim/contacts.h"
#include "sim/narrow_phase.h"

namespace ir2l::sim::hd {
namespace {

constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;
constexpr float kContactFriction = 1.0f;

// ---- solver -------------------------------------------------------------------------------------------

// the robot's inverse mass matrix about its origin (closed form via the yaw Schur complement)
struct RobotInverse {
  float m_inv, s, co, a_over_m, i_eff_inv;
  IR2L_HD RobotInverse(const RobotModel& rm, float sin_yaw, float cos_yaw) {
    // the model's fields may be double or float: combine in double, store float
    const double m = static_cast<double>(rm.mass_kg);
    const double a = m * static_cast<double>(rm.com_offset_m);
    const double i_o = static_cast<double>(rm.yaw_inertia_origin_kgm2);
    m_inv = static_cast<float>(1.0 / m);
    s = sin_yaw;
    co = cos_yaw;
    a_over_m = static_cast<float>(a / m);
    i_eff_inv = static_cast<float>(1.0 / (i_o - a * a / m));
  }
  // generalized acceleration (or velocity change) for generalized force (fx, fy, t)
  IR2L_HD void apply(float fx, float fy, float t, float out[3]) const {
    const float alpha = (t + a_over_m * (s * fx - co * fy)) * i_eff_inv;
    out[0] = fx * m_inv + a_over_m * s * alpha;
    out[1] = fy * m_inv - a_over_m * co * alpha;
    out[2] = alpha;
  }
};

struct Row {
  float ja[3], ga[3], jb[3], gb[3];  // Jacobians of A and B and their velocity responses
  float k_inv;
};

struct SolverContact {
  int a, b;  // 0 robot, 1 box, -1 static
  Row n, t;
  float vn_target;  // allowed approach speed (speculative for a gap)
  float lam_n, lam_t;
  float nx, ny, depth;
  float inv_a, inv_b;  // translational inverse masses for the positional correction
  bool pinned;         // robot-box contact pushing the box into a button (shock propagation)
};

IR2L_HD void body_row(int body, const RobotInverse& ri, float box_m_inv, float box_i_inv, Vec2 r, Vec2 d, float j[3],
                      float g[3]) {
  if (body < 0) {
    j[0] = j[1] = j[2] = g[0] = g[1] = g[2] = 0.0f;
    return;
  }
  j[0] = d.x;
  j[1] = d.y;
  j[2] = cross(r, d);
  if (body == 0) {
    ri.apply(j[0], j[1], j[2], g);
  } else {
    g[0] = d.x * box_m_inv;
    g[1] = d.y * box_m_inv;
    g[2] = j[2] * box_i_inv;
  }
}

IR2L_HD inline float dot3(const float a[3], const float b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// returns whether the row changed its accumulated impulse
IR2L_HD bool solve_row(const Row& row, int a, int b, float vel[2][3], float target, float* acc, float lo, float hi) {
  float vrel = 0.0f;
  if (b >= 0) vrel += dot3(row.jb, vel[b]);
  if (a >= 0) vrel -= dot3(row.ja, vel[a]);
  float lam = *acc + row.k_inv * (target - vrel);
  lam = std::clamp(lam, lo, hi);
  const float dl = lam - *acc;
  *acc = lam;
  if (b >= 0) {
    for (int k = 0; k < 3; ++k) vel[b][k] += dl * row.gb[k];
  }
  if (a >= 0) {
    for (int k = 0; k < 3; ++k) vel[a][k] -= dl * row.ga[k];
  }
  return dl != 0.0f;
}

// The velocity passes of resolve_contacts on the contact-space (Delassus) matrix: rows 2i
// (tangent) and 2i+1 (normal) of contact i, each a 6-vector J over (robot, box) with the signs of
// the pair built in (relative velocity = J v), G = M^-1 J^T its velocity response and
// W[s][r] = J_r . G_s the coupling of rows r and s. The relative velocities u = J v are kept and
// updated by u += dl W[s] when row s changes its impulse by dl, so a row costs a few scalar
// operations and one short vector update instead of two 3-D dot products and two 3-D updates.
// Same sweeps, same order, same clamps as the velocity-space passes: equal up to rounding.
// C: the number of contacts (a compile-time constant, so u, lam and W live in registers).
template <int C>
IR2L_HD void delassus_passes(SolverContact* sc, float vel[2][3]) {
  constexpr int N = 2 * C;
  constexpr int count = C;
  alignas(32) float jt[6][N] = {};  // J transposed: jt[k][r]
  alignas(32) float g[N][6] = {};
  alignas(32) float w[N][N];
  alignas(32) float u[N];
  float lam[N] = {}, kinv[N] = {}, target[N] = {};
  auto fill = [&](int r, const Row& row, int a, int b) {
    if (a >= 0) {
      for (int k = 0; k < 3; ++k) {
        jt[3 * a + k][r] = -row.ja[k];
        g[r][3 * a + k] = -row.ga[k];
      }
    }
    if (b >= 0) {
      for (int k = 0; k < 3; ++k) {
        jt[3 * b + k][r] = row.jb[k];
        g[r][3 * b + k] = row.gb[k];
      }
    }
    kinv[r] = row.k_inv;
  };
  for (int i = 0; i < count; ++i) {
    fill(2 * i, sc[i].t, sc[i].a, sc[i].b);
    fill(2 * i + 1, sc[i].n, sc[i].a, sc[i].b);
    target[2 * i + 1] = sc[i].vn_target;
  }
  const float v6[6] = {vel[0][0], vel[0][1], vel[0][2], vel[1][0], vel[1][1], vel[1][2]};
  for (int r = 0; r < N; ++r) u[r] = 0.0f;
  for (int k = 0; k < 6; ++k) {
    for (int r = 0; r < N; ++r) u[r] += v6[k] * jt[k][r];
  }
  for (int s = 0; s < N; ++s) {
    for (int r = 0; r < N; ++r) w[s][r] = 0.0f;
    for (int k = 0; k < 6; ++k) {
      for (int r = 0; r < N; ++r) w[s][r] += g[s][k] * jt[k][r];
    }
  }
  auto solve = [&](int r, float lo, float hi) {
    const float l = std::clamp(lam[r] + kinv[r] * (target[r] - u[r]), lo, hi);  // as solve_row
    const float dl = l - lam[r];
    lam[r] = l;
    for (int k = 0; k < N; ++k) u[k] += dl * w[r][k];
    return dl != 0.0f;
  };
  for (int it = 0; it < kVelocityIterations; ++it) {
    bool changed = false;
#if defined(__CUDA_ARCH__)
#pragma unroll
#elif !defined(__CUDACC__)
#pragma GCC unroll 8
#endif
    for (int i = 0; i < count; ++i) {
      const float fmax = kContactFriction * lam[2 * i + 1];
      changed |= solve(2 * i, -fmax, fmax);
      changed |= solve(2 * i + 1, 0.0f, 1e30f);
    }
    // a pass that changed nothing is a fixed point: the remaining passes would repeat it exactly
    if (!changed) break;
  }
  float out[6] = {v6[0], v6[1], v6[2], v6[3], v6[4], v6[5]};
  for (int r = 0; r < 2 * count; ++r) {
    for (int k = 0; k < 6; ++k) out[k] += lam[r] * g[r][k];
  }
  for (int k = 0; k < 3; ++k) {
    vel[0][k] = out[k];
    vel[1][k] = out[3 + k];
  }
  for (int i = 0; i < count; ++i) {
    sc[i].lam_t = lam[2 * i];
    sc[i].lam_n = lam[2 * i + 1];
  }
}

IR2L_HD void resolve_contacts(const RobotModel& robot_model, const BoxModel& box_model, RobotBody& robot, BoxBody& box,
                              const Vec2* buttons, int num_buttons, float button_radius_m, float h_s,
                              ContactResult* result) {
  if (result) *result = ContactResult{};
  const float robot_co = std::cos(robot.yaw), robot_s = std::sin(robot.yaw);  // once per call
  ContactPoint points[kMaxContacts];  // not value-initialised: only the first count are read
  const int count = collect_impl(robot_model, box_model, robot, robot_co, robot_s, box, buttons, num_buttons,
                                 button_radius_m, points, kMaxContacts);
  if (count == 0) return;

  const RobotInverse ri(robot_model, robot_s, robot_co);
  const float box_m_inv = 1.0f / f32(box_model.mass_kg);
  const float box_i_inv = 1.0f / f32(box_model.yaw_inertia_kgm2);
  const float robot_m_inv = static_cast<float>(1.0 / static_cast<double>(robot_model.mass_kg));
  const float inv_h = h_s > 0.0f ? 1.0f / h_s : 0.0f;
  const Vec2 ro = v2(robot.x, robot.y), bo = v2(box.x, box.y);

  SolverContact sc[kMaxContacts];
  uint32_t touched = 0;
  bool robot_box = false;
  for (int i = 0; i < count; ++i) {
    const ContactPoint& cp = points[i];
    SolverContact& c = sc[i];
    switch (cp.pair) {
      case ContactPair::robot_box:
        c.a = 0;
        c.b = 1;
        robot_box = true;
        break;
      case ContactPair::robot_button:
        c.a = 0;
        c.b = -1;
        if (cp.button < 32) touched |= 1u << cp.button;
        break;
      case ContactPair::box_button:
        c.a = 1;
        c.b = -1;
        break;
    }
    const Vec2 p = v2(cp.px, cp.py), n = v2(cp.nx, cp.ny), t = v2(-cp.ny, cp.nx);
    const Vec2 ra = p - (c.a == 0 ? ro : bo), rb = p - bo;
    body_row(c.a, ri, box_m_inv, box_i_inv, ra, n, c.n.ja, c.n.ga);
    body_row(c.b, ri, box_m_inv, box_i_inv, rb, n, c.n.jb, c.n.gb);
    body_row(c.a, ri, box_m_inv, box_i_inv, ra, t, c.t.ja, c.t.ga);
    body_row(c.b, ri, box_m_inv, box_i_inv, rb, t, c.t.jb, c.t.gb);
    const float kn = dot3(c.n.ja, c.n.ga) + dot3(c.n.jb, c.n.gb);
    const float kt = dot3(c.t.ja, c.t.ga) + dot3(c.t.jb, c.t.gb);
    c.n.k_inv = kn > 0.0f ? 1.0f / kn : 0.0f;
    c.t.k_inv = kt > 0.0f ? 1.0f / kt : 0.0f;
    c.vn_target = std::min(cp.depth, 0.0f) * inv_h;  // a gap may close within this substep
    c.lam_n = c.lam_t = 0.0f;
    c.nx = cp.nx;
    c.ny = cp.ny;
    c.depth = cp.depth;
    c.inv_a = c.a == 0 ? robot_m_inv : box_m_inv;
    c.inv_b = c.b == 1 ? box_m_inv : 0.0f;
  }

  // Shock propagation: a robot-box contact whose normal pushes the box into a button it touches is
  // "pinned". With the 40:1 mass ratio the robot-box-button chain converges far too slowly under
  // plain Gauss-Seidel, so after the regular passes such contacts get an extra pass with the box
  // frozen (the robot alone responds), and the positional correction moves only the robot there.
  bool any_pinned = false;
  for (int i = 0; i < count; ++i) {
    SolverContact& c = sc[i];
    c.pinned = false;
    if (c.a != 0 || c.b != 1) continue;
    for (int j = 0; j < count && !c.pinned; ++j) {
      if (points[j].pair != ContactPair::box_button) continue;
      c.pinned = c.nx * points[j].nx + c.ny * points[j].ny > 0.3f;
    }
    any_pinned = any_pinned || c.pinned;
  }

  float vel[2][3] = {{robot.vx, robot.vy, robot.wz}, {box.vx, box.vy, box.wz}};
  const float v0[3] = {robot.vx, robot.vy, robot.wz};
  if (count == 1) {
    delassus_passes<1>(sc, vel);
  } else if (count == 2) {
    delassus_passes<2>(sc, vel);
  } else if (count == 3) {
    delassus_passes<3>(sc, vel);
  } else if (count == 4) {
    delassus_passes<4>(sc, vel);
  } else if (count == 5) {
    delassus_passes<5>(sc, vel);
  } else if (count == 6) {
    delassus_passes<6>(sc, vel);
  } else {  // many contacts (rare): the velocity-space passes, same math
    for (int it = 0; it < kVelocityIterations; ++it) {
      bool changed = false;
      for (int i = 0; i < count; ++i) {
        SolverContact& c = sc[i];
        const float fmax = kContactFriction * c.lam_n;
        changed |= solve_row(c.t, c.a, c.b, vel, 0.0f, &c.lam_t, -fmax, fmax);
        changed |= solve_row(c.n, c.a, c.b, vel, c.vn_target, &c.lam_n, 0.0f, 1e30f);
      }
      // a pass that changed nothing is a fixed point: the remaining passes would repeat it
      if (!changed) break;
    }
  }
  if (any_pinned) {
    for (int it = 0; it < 2; ++it) {
      for (int i = 0; i < count; ++i) {
        SolverContact& c = sc[i];
        if (c.a == 1) {  // box-button: keep the box out of the button
          solve_row(c.n, c.a, c.b, vel, c.vn_target, &c.lam_n, 0.0f, 1e30f);
        } else if (c.pinned) {  // robot against the frozen box
          const float vrel = dot3(c.n.jb, vel[1]) - dot3(c.n.ja, vel[0]);
          const float k_robot = dot3(c.n.ja, c.n.ga);
          if (vrel < c.vn_target && k_robot > 0.0f) {
            const float dl = (c.vn_target - vrel) / k_robot;
            for (int k = 0; k < 3; ++k) vel[0][k] -= dl * c.n.ga[k];
          }
        }
      }
    }
  }
  robot.vx = vel[0][0];
  robot.vy = vel[0][1];
  robot.wz = vel[0][2];
  box.vx = vel[1][0];
  box.vy = vel[1][1];
  box.wz = vel[1][2];

  // positional correction (translations only); depth_now = depth - (dB - dA) . n
  int first_box_button = 0;
  while (first_box_button < count && points[first_box_button].pair != ContactPair::box_button) {
    ++first_box_button;
  }
  Vec2 disp[2] = {v2(0.0f, 0.0f), v2(0.0f, 0.0f)};
  for (int it = 0; it < kPositionIterations; ++it) {
    // box-button contacts first, so that pinned robot-box contacts see the box already placed
    for (int j = 0; j < count; ++j) {
      const int i = (j + (any_pinned ? first_box_button : 0)) % count;
      const SolverContact& c = sc[i];
      const Vec2 n = v2(c.nx, c.ny);
      const Vec2 da = c.a >= 0 ? disp[c.a] : v2(0.0f, 0.0f);
      const Vec2 db = c.b >= 0 ? disp[c.b] : v2(0.0f, 0.0f);
      const float depth = c.depth - dot(db - da, n);
      const float corr = depth - kContactSlopM;
      if (corr <= 0.0f) continue;
      const float inv_b = c.pinned ? 0.0f : c.inv_b;
      const float w = 1.0f / (c.inv_a + inv_b);
      disp[c.a] = disp[c.a] - (corr * c.inv_a * w) * n;
      if (c.b >= 0) disp[c.b] = disp[c.b] + (corr * inv_b * w) * n;
    }
  }
  robot.x += disp[0].x;
  robot.y += disp[0].y;
  box.x += disp[1].x;
  box.y += disp[1].y;

  if (result) {
    result->dvx = robot.vx - v0[0];
    result->dvy = robot.vy - v0[1];
    result->dwz = robot.wz - v0[2];
    result->touched_buttons = touched;
    result->robot_box = robot_box;
  }
}

}  // namespace
}  // namespace ir2l::sim::hd
