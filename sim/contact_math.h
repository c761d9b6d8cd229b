// Small vector helpers of the contact code (narrow_phase.h, contact_solver.h, box_floor_friction.h):
// Vec2 arithmetic and the float view of the models' fields. IR2L_HD with internal linkage, like
// the headers that use them (shared by the CPU and the CUDA backend).
#pragma once

#include "common/hd.h"
#include "sim/task_params.h"

namespace ir2l::sim::hd {
namespace {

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

}  // namespace
}  // namespace ir2l::sim::hd
