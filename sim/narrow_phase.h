// The narrow phase of sim/contacts.h (and its broad phase): the contact points between the robot
// (circle + nose square), the box (five squares) and the buttons (circles), shared by the CPU
// (contacts.cc wraps it) and the CUDA backend (sim/cuda/): every function is IR2L_HD and has internal
// linkage, so each translation unit gets its own copy. No std::vector, no exceptions.
//
// Pairs: circle-circle, circle-OBB (closest point; the deepest face when the centre is inside),
// OBB-OBB (SAT over the four face normals, the incident face clipped against the reference face's
// side planes, up to two points). Contacts act when their separation is at most kContactSlopM.
#pragma once

#include <algorithm>
#include <cmath>

#include "common/hd.h"
#include "sim/contact_math.h"
#include "sim/contacts.h"

namespace ir2l::sim::hd {
namespace {

constexpr float kBroadPhaseMarginM = 0.05f;  // motion allowance of the broad phase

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
