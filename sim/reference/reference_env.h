// N worlds of one task on Box2D 2.4.1, behind the interface of BatchEnv (sim/batch_env.h): the
// physics twin the throughput benchmarks compare against. Layouts come from the same
// sim::reset_world as BatchEnv's (identical for the same seed); each env step runs the Box2D world
// (10 substeps), copies the Box2D robot and box state into the World and then applies the plain
// twin's task rules of sim/task_rules.cc step_world in the same order (dense reward, hazard cost,
// buttons timer, goal event with re-spawn, episode end with auto-reset to a fresh Box2D world) and
// writes every observation feature-major, i.e. the same work as BatchEnv::step.
//
// Accelerometer: Box2D reports no acceleration. It is the plain twin's formula (MuJoCo's forward
// acceleration without the implicit damping, MODEL.md §3.2) at the final Box2D state, plus, while the
// robot touches the box or a button (Box2D contact test), the last substep's velocity change not explained by the free
// dynamics (the contact impulse / h, as the twin adds it).
#pragma once

#include <cstdint>
#include <vector>

#include "sim/batch_env.h"
#include "sim/reference/box2d_world.h"
#include "sim/task_params.h"
#include "sim/world.h"

namespace ir2l::sim::reference {

struct ReferenceEnvOptions {
  int num_threads = 0;  // 0: OpenMP default
  ReferenceOptions physics;
};

class ReferenceEnv {
 public:
  ReferenceEnv(const TaskParams& params, int num_worlds, uint64_t seed, ReferenceEnvOptions options = {});

  int num_worlds() const { return num_worlds_; }
  int stride() const { return stride_; }  // padded like BatchEnv's (multiple of kBlock)
  const TaskParams& params() const { return params_; }
  uint64_t seed() const { return seed_; }

  // resets every world to episode 0 (layouts of sim::reset_world) and writes the first observations
  void reset(float* obs);
  // actions: [2][stride] (u0 thrust, u1 turn), clipped to [-1, 1] (NaN acts as 0); same outputs
  // and auto-reset semantics as BatchEnv::step
  void step(const float* actions, const StepOutput& out);
  // writes the current observation of every world (no state change)
  void observe(float* obs) const;

  // the task-level state of world w (robot and box copied from Box2D after each step)
  const World& world(int w) const { return worlds_[static_cast<size_t>(w)]; }
  const Box2DWorld& box2d(int w) const { return box2d_[static_cast<size_t>(w)]; }

 private:
  Box2DWorld make_box2d(const World& world) const;
  void reset_one(int w, uint32_t episode);
  int threads() const;

  TaskParams params_;
  RobotModel substep_model_;  // params_.robot_model with substeps = 1: the env step is driven here
  int num_worlds_;
  int stride_;
  uint64_t seed_;
  ReferenceEnvOptions options_;
  std::vector<World> worlds_;
  std::vector<Box2DWorld> box2d_;
};

}  // namespace ir2l::sim::reference
