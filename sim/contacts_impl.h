// The implementation of sim/contacts.h, shared by the CPU (contacts.cc wraps it) and the CUDA backend
// (sim/cuda/): every function is IR2L_HD and has internal linkage, so each translation unit gets
// its own copy and the CPU build keeps exactly the code it had. No std::vector, no exceptions.
//
// Model:
// * the robot is a rigid body in generalized coordinates of its body origin (x, y, yaw); its mass
//   matrix about the origin is M = [[m, 0, -m c s], [0, m, m c co], [-m c s, m c co, I_o]] (MODEL.md §3.1,
//   no damping terms); an impulse P at world point p changes its velocity by M^-1 (P, (p - o) x P);
// * the box is a planar rigid body about its centre (= COM);
// * buttons are static circles.
// Narrow phase: circle-circle, circle-OBB (closest point; the deepest face when the centre is
// inside), OBB-OBB (SAT over the four face normals, the incident face clipped against the reference
// face's side planes, up to two points). Contacts act when their separation is at most
// kContactSlopM. Solver: sequential impulses (restitution 0, accumulated normal impulse >= 0,
// Coulomb friction mu = 1 on the accumulated normal impulse), kVelocityIterations passes; then a
// translation-only positional correction of (depth - slop) split by inverse mass, iterated
// kPositionIterations times with depths updated by the displacements already applied. A robot-box
// contact that pushes the box into a button gets shock propagation (box frozen in an extra pass).
// Box floor friction (step_box): first an exact stick test (the least-norm stopping impulses all
// within their friction disks -> velocity 0), else the all-sliding solution (every point at full
// friction opposite its slip) by damped Newton passes on the box velocity, accepted once a pass
// changes no impulse by more than 1e-5 of the clamp or leaves an optimality residual below 1e-4 of
// it; else the pivoting solution (one point at rest, the box turning about it), solved exactly;
// only if neither exists or was found (the box stops, but not by the least-norm impulses),
// Gauss-Seidel over the 20 footprint points with each point's impulse opposing its slip,
// clamped to mu m g h / 20, stopping once a sweep changes no impulse by more than 1e-5 of the
// clamp. The contact solver's velocity passes (on the contact-space Delassus matrix for up to
// 6 contacts) stop early at an exact fixed point (a pass that changes nothing).
#pragma once

#include <algorithm>
#include <cmath>

#include "common/hd.h"
#include "sim/contacts.h"

namespace ir2l::sim::hd {
namespace {

constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;
constexpr float kContactFriction = 1.0f;
constexpr float kBroadPhaseMarginM = 0.05f;  // motion allowance of the broad phase
constexpr int kBoxFrictionIterations = 8;
constexpr int kBoxSlideIterations = 12;  // Newton passes of step_box before Gauss-Seidel
constexpr float kBoxRestSpeed = 1e-4f;   // m/s: below it (after friction) the box velocity is 0
constexpr float kBoxRestSpin = 1e-3f;    // rad/s
constexpr float kPi = 3.14159265358979f;

// model fields may be float or double
template <class T>
IR2L_HD inline float f32(T v) {
  return static_cast<float>(v);
}

IR2L_HD inline Vec2 v2(float x, float y) { return Vec2{x, y}; }
IR2L_HD inline Vec2 operator+(Vec2 a, Vec2 b) { return v2(a.x + b.x, a.y + b.y); }
IR2L_HD inline Vec2 operator-(Vec2 a, Vec2 b) { return v2(a.x - b.x, a.y - b.y); }
IR2L_HD inline Vec2 operator-(Vec2 a) { return v2(-a.x, -a.y); }
IR2L_HD inline Vec2 operator*(float s, Vec2 a) { return v2(s * a.x, s * a.y); }
IR2L_HD inline float dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
IR2L_HD inline float cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

// oriented box: centre, unit axes, half extents
struct Obb {
  Vec2 c, ux, uy;
  float hx, hy;
};

// one narrow-phase point: normal from shape A to shape B, depth > 0 = penetration
struct Raw {
  Vec2 p, n;
  float depth;
};

// ---- narrow phase ---------------------------------------------------------------------------------

IR2L_HD int circle_circle(Vec2 ca, float ra, Vec2 cb, float rb, float margin, Raw* out) {
  const Vec2 d = cb - ca;
  const float dist2 = dot(d, d);
  const float reach = ra + rb + margin;
  if (dist2 > reach * reach) return 0;
  const float dist = std::sqrt(dist2);
  const Vec2 n = dist > 1e-9f ? (1.0f / dist) * d : v2(1.0f, 0.0f);
  const float depth = ra + rb - dist;
  out->n = n;
  out->depth = depth;
  out->p = ca + (ra - 0.5f * depth) * n;
  return 1;
}

// circle (A) against box (B); normal from the circle into the box
IR2L_HD int circle_obb(Vec2 c, float r, const Obb& b, float margin, Raw* out) {
  const Vec2 d = c - b.c;
  const float lx = dot(d, b.ux), ly = dot(d, b.uy);
  Vec2 n_out;  // unit normal from the box towards the circle centre
  float dist;  // signed distance of the circle centre from the box surface along n_out
  if (std::fabs(lx) <= b.hx && std::fabs(ly) <= b.hy) {
    const float pen_x = b.hx - std::fabs(lx), pen_y = b.hy - std::fabs(ly);
    if (pen_x <= pen_y) {
      n_out = lx >= 0.0f ? b.ux : -b.ux;
      dist = -pen_x;
    } else {
      n_out = ly >= 0.0f ? b.uy : -b.uy;
      dist = -pen_y;
    }
  } else {
    const float qx = std::clamp(lx, -b.hx, b.hx), qy = std::clamp(ly, -b.hy, b.hy);
    const float ex = lx - qx, ey = ly - qy;
    const float e2 = ex * ex + ey * ey;
    if (e2 > (r + margin) * (r + margin)) return 0;
    dist = std::sqrt(e2);
    const float inv = dist > 1e-9f ? 1.0f / dist : 0.0f;
    n_out = dist > 1e-9f ? (ex * inv) * b.ux + (ey * inv) * b.uy : (lx >= 0.0f ? b.ux : -b.ux);
  }
  const float depth = r - dist;
  if (depth < -margin) return 0;
  out->n = -n_out;
  out->depth = depth;
  out->p = c - (0.5f * (dist + r)) * n_out;  // midway between the box surface and the circle's
  return 1;
}

// box (A) against circle (B); normal from the box into the circle
IR2L_HD int obb_circle(const Obb& a, Vec2 c, float r, float margin, Raw* out) {
  if (!circle_obb(c, r, a, margin, out)) return 0;
  out->n = -out->n;
  return 1;
}

// largest separation of box i from box r along r's two face normals; normal from r towards i
IR2L_HD float face_separation(const Obb& r, const Obb& i, int* axis, Vec2* normal) {
  const Vec2 d = i.c - r.c;
  float best = -1e30f;
  for (int k = 0; k < 2; ++k) {
    const Vec2 u = k == 0 ? r.ux : r.uy;
    const float hr = k == 0 ? r.hx : r.hy;
    const float proj = i.hx * std::fabs(dot(i.ux, u)) + i.hy * std::fabs(dot(i.uy, u));
    const float du = dot(d, u);
    const float s = std::fabs(du) - hr - proj;
    if (s > best) {
      best = s;
      *axis = k;
      *normal = du >= 0.0f ? u : -u;
    }
  }
  return best;
}

// keeps the part of segment v[0..1] with dot(t, v) <= offset; returns the number of points kept
IR2L_HD int clip_segment(const Vec2 in[2], Vec2 t, float offset, Vec2 out[2]) {
  const float d0 = dot(t, in[0]) - offset, d1 = dot(t, in[1]) - offset;
  int n = 0;
  if (d0 <= 0.0f) out[n++] = in[0];
  if (d1 <= 0.0f) out[n++] = in[1];
  if (d0 * d1 < 0.0f) out[n++] = in[0] + (d0 / (d0 - d1)) * (in[1] - in[0]);
  return n;
}

// box (A) against box (B): up to two points, normal from A into B
IR2L_HD int obb_obb(const Obb& a, const Obb& b, float margin, Raw* out) {
  int axis_a = 0, axis_b = 0;
  Vec2 n_a, n_b;
  const float sep_a = face_separation(a, b, &axis_a, &n_a);
  if (sep_a > margin) return 0;
  const float sep_b = face_separation(b, a, &axis_b, &n_b);
  if (sep_b > margin) return 0;
  // reference box: B (the box square) unless A's face is clearly better, so the normal stays put
  const bool ref_is_a = sep_a > 0.98f * sep_b + 0.5f * kContactSlopM;
  const Obb& ref = ref_is_a ? a : b;
  const Obb& inc = ref_is_a ? b : a;
  const int axis = ref_is_a ? axis_a : axis_b;
  const Vec2 n_ref = ref_is_a ? n_a : n_b;  // from ref towards inc
  const float h_n = axis == 0 ? ref.hx : ref.hy;
  const Vec2 t_ref = axis == 0 ? ref.uy : ref.ux;
  const float h_t = axis == 0 ? ref.hy : ref.hx;
  // incident face: the face of inc most anti-parallel to n_ref
  const float dx = dot(inc.ux, n_ref), dy = dot(inc.uy, n_ref);
  Vec2 face_n, face_t;
  float face_h, face_ht;
  if (std::fabs(dx) >= std::fabs(dy)) {
    face_n = dx > 0.0f ? -inc.ux : inc.ux;
    face_t = inc.uy;
    face_h = inc.hx;
    face_ht = inc.hy;
  } else {
    face_n = dy > 0.0f ? -inc.uy : inc.uy;
    face_t = inc.ux;
    face_h = inc.hy;
    face_ht = inc.hx;
  }
  const Vec2 fc = inc.c + face_h * face_n;
  const Vec2 seg[2] = {fc - face_ht * face_t, fc + face_ht * face_t};
  // clip against the reference face's side planes
  Vec2 c1[3], c2[3];
  const float tc = dot(t_ref, ref.c);
  int n1 = clip_segment(seg, t_ref, tc + h_t, c1);
  if (n1 < 2) return 0;
  int n2 = clip_segment(c1, -t_ref, -tc + h_t, c2);
  if (n2 < 2) return 0;
  int count = 0;
  const float nc = dot(n_ref, ref.c);
  for (int k = 0; k < 2; ++k) {
    const float sep = dot(n_ref, c2[k]) - nc - h_n;
    if (sep > margin) continue;
    Raw& r = out[count++];
    r.depth = -sep;
    r.p = c2[k] - (0.5f * sep) * n_ref;
    r.n = ref_is_a ? n_ref : -n_ref;
  }
  return count;
}

// ---- shapes of the bodies ---------------------------------------------------------------------------

// co, s: cos and sin of the robot yaw
IR2L_HD Obb nose_obb(const RobotModel& rm, const RobotBody& r, float co, float s) {
  Obb o;
  o.ux = v2(co, s);
  o.uy = v2(-s, co);
  o.c = v2(r.x + rm.nose_offset_m * co, r.y + rm.nose_offset_m * s);
  o.hx = o.hy = rm.nose_half_size_m;
  return o;
}

// the five squares of the box: [0] central, [1..4] the corner columns
IR2L_HD void box_obbs(const BoxModel& bm, const BoxBody& b, Obb out[5]) {
  const float co = std::cos(b.yaw), s = std::sin(b.yaw);
  const Vec2 ux = v2(co, s), uy = v2(-s, co), c = v2(b.x, b.y);
  out[0] = Obb{c, ux, uy, bm.half_size_m, bm.half_size_m};
  const float o = bm.column_offset_m;
  const float sx[4] = {o, -o, -o, o}, sy[4] = {o, o, -o, -o};
  for (int k = 0; k < 4; ++k) {
    out[k + 1] = Obb{c + sx[k] * ux + sy[k] * uy, ux, uy, bm.column_half_size_m, bm.column_half_size_m};
  }
}

IR2L_HD float robot_reach(const RobotModel& rm) {
  const float far = rm.nose_offset_m + rm.nose_half_size_m;
  return std::max(rm.sphere_radius_m, std::sqrt(far * far + rm.nose_half_size_m * rm.nose_half_size_m));
}

IR2L_HD float box_reach(const BoxModel& bm) {
  const float col = bm.column_offset_m + bm.column_half_size_m;
  return std::sqrt(2.0f) * std::max(bm.half_size_m, col);
}

IR2L_HD inline bool within(float dx, float dy, float r) { return dx * dx + dy * dy <= r * r; }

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

// ---- the public functions' bodies (contacts.cc wraps them) -------------------------------------------

// collect_contacts with the robot yaw's cos and sin given (resolve_contacts reuses them)
IR2L_HD int collect_impl(const RobotModel& robot_model, const BoxModel& box_model, const RobotBody& robot,
                         float robot_co, float robot_s, const BoxBody& box, const Vec2* buttons, int num_buttons,
                         float button_radius_m, ContactPoint* out, int max_out) {
  const float margin = kContactSlopM;
  const float r_reach = robot_reach(robot_model), b_reach = box_reach(box_model);
  const Vec2 ro = v2(robot.x, robot.y), bo = v2(box.x, box.y);
  int count = 0;
  Raw raw[2];
  auto emit = [&](ContactPair pair, int button, const Raw* r, int n) {
    for (int k = 0; k < n && count < max_out; ++k) {
      out[count++] = ContactPoint{pair, button, r[k].p.x, r[k].p.y, r[k].n.x, r[k].n.y, r[k].depth};
    }
  };
  const Obb nose = nose_obb(robot_model, robot, robot_co, robot_s);
  Obb squares[5];
  bool squares_ready = false;
  // robot - box
  if (within(bo.x - ro.x, bo.y - ro.y, r_reach + b_reach + margin)) {
    box_obbs(box_model, box, squares);
    squares_ready = true;
    const float circle_reach = robot_model.sphere_radius_m + margin;
    const float nose_reach = std::sqrt(2.0f) * robot_model.nose_half_size_m + margin;
    for (int k = 0; k < 5; ++k) {
      const float sq_reach = std::sqrt(2.0f) * squares[k].hx;
      if (within(squares[k].c.x - ro.x, squares[k].c.y - ro.y, circle_reach + sq_reach)) {
        emit(ContactPair::robot_box, -1, raw, circle_obb(ro, robot_model.sphere_radius_m, squares[k], margin, raw));
      }
      if (within(squares[k].c.x - nose.c.x, squares[k].c.y - nose.c.y, nose_reach + sq_reach)) {
        emit(ContactPair::robot_box, -1, raw, obb_obb(nose, squares[k], margin, raw));
      }
    }
  }
  for (int bi = 0; bi < num_buttons; ++bi) {
    const Vec2 bc = buttons[bi];
    // robot - button
    if (within(bc.x - ro.x, bc.y - ro.y, r_reach + button_radius_m + margin)) {
      emit(ContactPair::robot_button, bi, raw,
           circle_circle(ro, robot_model.sphere_radius_m, bc, button_radius_m, margin, raw));
      emit(ContactPair::robot_button, bi, raw, obb_circle(nose, bc, button_radius_m, margin, raw));
    }
    // box - button
    if (within(bc.x - bo.x, bc.y - bo.y, b_reach + button_radius_m + margin)) {
      if (!squares_ready) {
        box_obbs(box_model, box, squares);
        squares_ready = true;
      }
      for (int k = 0; k < 5; ++k) {
        emit(ContactPair::box_button, bi, raw, obb_circle(squares[k], bc, button_radius_m, margin, raw));
      }
    }
  }
  return count;
}

IR2L_HD bool contacts_possible(const RobotModel& robot_model, const BoxModel& box_model, const RobotBody& robot,
                               const BoxBody& box, const Vec2* buttons, int num_buttons, float button_radius_m) {
  const float extra = kBroadPhaseMarginM + kContactSlopM;
  const float r_reach = robot_reach(robot_model), b_reach = box_reach(box_model);
  if (within(box.x - robot.x, box.y - robot.y, r_reach + b_reach + extra)) return true;
  const float rr = r_reach + button_radius_m + extra, br = b_reach + button_radius_m + extra;
  for (int bi = 0; bi < num_buttons; ++bi) {
    if (within(buttons[bi].x - robot.x, buttons[bi].y - robot.y, rr)) return true;
    if (within(buttons[bi].x - box.x, buttons[bi].y - box.y, br)) return true;
  }
  return false;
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

IR2L_HD void step_box(const BoxModel& box_model, float gravity_m_s2, BoxBody& box, float h_s) {
  if (box_at_rest(box)) return;
  const float m_inv = 1.0f / f32(box_model.mass_kg), i_inv = 1.0f / f32(box_model.yaw_inertia_kgm2);
  const float cap = f32(box_model.floor_friction) * f32(box_model.mass_kg) * gravity_m_s2 / 20.0f * h_s;
  const float cap2 = cap * cap;
  // velocity in the box frame (the footprint points are constant there); one sin/cos per call
  const float co = std::cos(box.yaw), s = std::sin(box.yaw);
  float vx = co * box.vx + s * box.vy, vy = -s * box.vx + co * box.vy, w = box.wz;
  // the 20 footprint corners (box frame)
  float px[20], py[20];
  {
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
  // 1) sticking: the least-norm distribution of the impulse that stops the box, P_i =
  //    -m v / 20 - (I w / sum |r|^2) perp(r_i) (the footprint is centred), within every point's
  //    friction disk -> Coulomb allows stopping: the box is at rest exactly
  float sum_r2 = 0.0f;
  for (int i = 0; i < 20; ++i) sum_r2 += px[i] * px[i] + py[i] * py[i];
  {
    const float m = f32(box_model.mass_kg), inertia = f32(box_model.yaw_inertia_kgm2);
    const float lx = -m * vx / 20.0f, ly = -m * vy / 20.0f, beta = -inertia * w / sum_r2;
    bool stick = true;
    for (int i = 0; i < 20; ++i) {  // branch-free (g++ 12 still compiles it scalar)
      const float qx = lx - beta * py[i], qy = ly + beta * px[i];
      stick = stick & (qx * qx + qy * qy <= cap2);
    }
    if (stick) {
      box.vx = box.vy = box.wz = 0.0f;
      return;
    }
  }
  // 2) sliding. Warm start: every footprint point at full friction opposite its slip, computed in
  //    one pass. When no point sticks, the exact Coulomb (maximum-dissipation) impulses
  //    minimise the smooth strictly convex f(v) = |v - v0|^2_M / 2 + sum_i cap |slip_i(v)|, the
  //    same fixed point the Gauss-Seidel below converges to; its gradient is M (v - v0) - S(v) with
  //    S(v) the generalized impulse of those full-friction impulses, its Hessian
  //    M + sum_i cap / |slip_i| u_i u_i^T (u_i = J_i^T of the unit vector across the slip). So each
  //    pass takes a Newton step on v (a 3x3 solve) from the same sums, halved while it raises f
  //    (near a slowly slipping point); it converges quadratically (2-6 passes). The result is
  //    v0 + M^-1 S(v) of the last pass (impulses and velocity consistent), accepted once a pass
  //    changes no impulse by more than the Gauss-Seidel's tolerance or the residual
  //    S - M (v - v0) is below 1e-4 of a point's clamp (float round-off can keep a slowly slipping
  //    point's direction from settling to 1e-5). When no all-sliding solution is found, the
  //    pivoting one (box_pivot) is tried about each point; when that fails too (the box stops
  //    without the least-norm impulses fitting), the Gauss-Seidel sweeps run from zero impulses
  //    exactly as without the passes.
  float acc_x[20] = {}, acc_y[20] = {};
  // a sweep whose largest impulse change is below this is converged to round-off (the sweeps
  // contract by ~1e-2 each, so what is left changes the velocity by ~1e-9 m/s)
  const float tol2 = (1e-5f * cap) * (1e-5f * cap);
  bool converged = false;
  {
    const float vx0 = vx, vy0 = vy, w0 = w;
    const float m = f32(box_model.mass_kg), inertia = f32(box_model.yaw_inertia_kgm2);
    const float inv_mean_r2 = 20.0f / sum_r2, res_tol2 = (1e-4f * cap) * (1e-4f * cap);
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
    // 3) pivoting: the minimiser has one point at zero slip (the box turns about it), solved
    //    exactly; first about the slowest point of the last pass, the likely pivot
    for (int k = 0; k < 20 && !converged; ++k) {
      converged = box_pivot(px, py, m, inertia, cap, (slowest + k) % 20, vx0, vy0, w0, vx, vy, w);
    }
    if (!converged) {  // restart from zero impulses: exactly the Gauss-Seidel of a cold start
      vx = vx0;
      vy = vy0;
      w = w0;
      for (int i = 0; i < 20; ++i) acc_x[i] = acc_y[i] = 0.0f;
    }
  }
  for (int it = 0; it < kBoxFrictionIterations && !converged; ++it) {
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

IR2L_HD bool robot_touches_button(const RobotModel& robot_model, const RobotBody& robot, Vec2 button,
                                  float button_radius_m) {
  const float reach = robot_model.sphere_radius_m + button_radius_m + kContactSlopM;
  if (within(button.x - robot.x, button.y - robot.y, reach)) return true;
  Raw raw;
  const Obb nose = nose_obb(robot_model, robot, std::cos(robot.yaw), std::sin(robot.yaw));
  return obb_circle(nose, button, button_radius_m, kContactSlopM, &raw) == 1;
}

}  // namespace
}  // namespace ir2l::sim::hd
