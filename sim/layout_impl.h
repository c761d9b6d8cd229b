// The bodies of layout.h's functions for any parameter type P with TaskParams' field names (SimOps<P>
// gives the placement lists and reports failures): TaskParams on the CPU (layout.cc wraps them),
// the device parameters in the CUDA backend. Internal linkage: each translation unit its own copy.
#pragma once

#include <cmath>

#include "common/hd.h"
#include "common/philox.h"
#include "sim/sim_ops.h"
#include "sim/task_params.h"
#include "sim/world.h"

namespace ir2l::sim::hd {
namespace {

constexpr float kLayoutTwoPi = 6.283185307179586f;

struct Placed {
  Vec2 p;
  float keepout;
};

IR2L_HD float dist(Vec2 a, Vec2 b) {
  const float dx = a.x - b.x, dy = a.y - b.y;
  return std::sqrt(dx * dx + dy * dy);
}

// a point for object `index` of a group: its fixed location, else uniform in one of its rectangles
// (area-weighted) shrunk by the keepout, else in the extents shrunk by the keepout. False (after
// SimOps<P>::layout_failed, which throws on the CPU) when every rectangle is empty after shrinking.
template <class P, class PL>
IR2L_HD bool draw_placement(const P& params, const PL& pl, int index, CounterRng& rng, Vec2* out) {
  using Ops = SimOps<P>;
  if (index < Ops::num_locations(pl)) {
    *out = Ops::location(pl, index);
    return true;
  }
  const float k = pl.keepout_m;
  const int num_rects = Ops::num_rects(pl);
  if (num_rects == 0) {
    const Rect& e = params.placements_extents;
    const float x = rng.uniform(e.x0 + k, e.x1 - k);
    *out = {x, rng.uniform(e.y0 + k, e.y1 - k)};
    return true;
  }
  float total = 0;
  Rect shrunk[8];
  float area[8];
  int n = 0;
  for (int i = 0; i < num_rects; ++i) {
    const Rect& r = Ops::rect(pl, i);
    if (n == 8) break;
    Rect s{r.x0 + k, r.y0 + k, r.x1 - k, r.y1 - k};
    if (s.x1 <= s.x0 || s.y1 <= s.y0) continue;  // empty after shrinking: dropped
    shrunk[n] = s;
    area[n] = (s.x1 - s.x0) * (s.y1 - s.y0);
    total += area[n];
    ++n;
  }
  if (n == 0) {
    Ops::layout_failed(params, LayoutFailure::empty_placement);
    return false;
  }
  float pick = rng.uniform() * total;
  int chosen = n - 1;
  for (int i = 0; i < n; ++i) {
    if (pick < area[i]) {
      chosen = i;
      break;
    }
    pick -= area[i];
  }
  const Rect& s = shrunk[chosen];
  const float x = rng.uniform(s.x0, s.x1);
  *out = {x, rng.uniform(s.y0, s.y1)};
  return true;
}

IR2L_HD bool valid(Vec2 p, float keepout, const Placed* placed, int n) {
  for (int i = 0; i < n; ++i)
    if (dist(p, placed[i].p) < keepout + placed[i].keepout) return false;
  return true;
}

template <class P>
IR2L_HD void sample_layout(const P& params, CounterRng& rng, World& world) {
  using Ops = SimOps<P>;
  constexpr int kMaxObjects = 3 + kMaxButtons + kMaxHazards;
  Placed placed[kMaxObjects];
  bool failed = false;  // a placement list is unusable: no retry helps
  for (int attempt = 0; attempt < params.layout_tries && !failed; ++attempt) {
    int n = 0;
    bool ok = true;
    auto place = [&](const auto& pl, int index) -> Vec2 {
      for (int draw = 0; draw < params.placement_tries; ++draw) {
        Vec2 p;
        if (!draw_placement(params, pl, index, rng, &p)) {
          failed = true;
          break;
        }
        if (valid(p, pl.keepout_m, placed, n)) {
          placed[n++] = {p, pl.keepout_m};
          return p;
        }
        // a fixed location gives the same point every draw: no point in retrying it
        if (index < Ops::num_locations(pl)) break;
      }
      ok = false;
      return {};
    };
    const Vec2 robot = place(params.robot, 0);
    if (!ok) continue;
    const Vec2 goal = place(params.goal, 0);
    if (!ok) continue;
    const Vec2 box = place(params.box, 0);
    if (!ok) continue;
    for (int b = 0; b < params.buttons_num && ok; ++b) world.buttons[b] = place(params.buttons, b);
    if (!ok) continue;
    for (int k = 0; k < params.hazards_num && ok; ++k) world.hazards[k] = place(params.hazards, k);
    if (!ok) continue;

    world.x = robot.x;
    world.y = robot.y;
    world.yaw = params.robot_yaw_fixed ? params.robot_yaw_rad : rng.uniform() * kLayoutTwoPi;
    world.vx = world.vy = world.wz = 0;
    world.acc_fwd = world.acc_left = 0;
    world.goal = goal;
    world.box = {box.x, box.y, rng.uniform() * kLayoutTwoPi, 0, 0, 0};
    return;
  }
  if (!failed) Ops::layout_failed(params, LayoutFailure::no_layout);
}

template <class P>
IR2L_HD bool respawn_goal(const P& params, CounterRng& rng, World& world) {
  const float k = params.goal.keepout_m;
  const Vec2 robot{static_cast<float>(world.x), static_cast<float>(world.y)};
  const Vec2 box{world.box.x, world.box.y};
  for (int attempt = 0; attempt < params.goal_resample_tries; ++attempt) {
    Vec2 p;
    if (!draw_placement(params, params.goal, 0, rng, &p)) return false;
    if (dist(p, robot) < k + params.robot.keepout_m) continue;
    if (dist(p, box) < k + params.box.keepout_m) continue;
    bool ok = true;
    for (int b = 0; b < params.buttons_num && ok; ++b) ok = dist(p, world.buttons[b]) >= k + params.buttons.keepout_m;
    for (int h = 0; h < params.hazards_num && ok; ++h) ok = dist(p, world.hazards[h]) >= k + params.hazards.keepout_m;
    if (!ok) continue;
    world.goal = p;
    return true;
  }
  return false;
}

template <class P>
IR2L_HD int draw_goal_button(const P& params, CounterRng& rng, int previous) {
  if (params.buttons_num <= 0) return 0;
  if (params.button_goal_idx >= 0) return params.button_goal_idx;
  if (params.task == Task::buttons && !params.quirks.button_may_repeat && params.buttons_num > 1 && previous >= 0) {
    const int other = rng.index(params.buttons_num - 1);  // one of the others
    return other >= previous ? other + 1 : other;
  }
  return rng.index(params.buttons_num);
}

template <class P>
IR2L_HD Vec2 goal_position(const P& params, const World& world) {
  if (params.task == Task::buttons) {
    if (params.quirks.button_goal_lidar_origin) return {0, 0};
    return world.buttons[world.goal_button];
  }
  return world.goal;
}

}  // namespace
}  // namespace ir2l::sim::hd
