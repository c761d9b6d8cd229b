// Layout sampling, goal re-spawn and button draws: the bodies are in layout_impl.h (shared with the
// CUDA backend); SimOps<TaskParams> (sim_ops.h) turns a failed layout into LayoutError.
#include "sim/layout.h"

#include "sim/layout_impl.h"

namespace ir2l::sim {

void sample_layout(const TaskParams& params, CounterRng& rng, World& world) { hd::sample_layout(params, rng, world); }

bool respawn_goal(const TaskParams& params, CounterRng& rng, World& world) {
  return hd::respawn_goal(params, rng, world);
}

int draw_goal_button(const TaskParams& params, CounterRng& rng, int previous) {
  return hd::draw_goal_button(params, rng, previous);
}

Vec2 goal_position(const TaskParams& params, const World& world) { return hd::goal_position(params, world); }

}  // namespace ir2l::sim
