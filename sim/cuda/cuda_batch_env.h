// N worlds of one task stepped on the GPU, one thread per world, running the plain twin's own rules
// (sim/task_rules_impl.h compiled for the device). The state lives in device memory as structure of
// arrays with WorldState's layout (padded stride, buttons and hazards block-interleaved), so
// download() and upload() copy it field by field to and from a WorldState.
//
// Mirrors sim::BatchEnv: reset, step (same-step auto-reset, terminal_obs, goal_met), observe. Every
// pointer passed to reset / step / observe is a DEVICE pointer with BatchEnv's layouts:
// obs[f * stride + w], actions[2][stride], reward / cost / done / goal_met [stride]. Calls are
// asynchronous on the environment's stream; synchronize() waits and reports a failed layout (the
// CPU throws LayoutError inside reset_world; the GPU records it and this throws std::runtime_error).
// Plain C++ header: no CUDA headers, usable from host-compiled code.
#pragma once

#include <cstdint>
#include <memory>

#include "sim/batch_env.h"
#include "sim/task_params.h"
#include "sim/world_state.h"

namespace ir2l::sim::cuda {

class CudaBatchEnv {
 public:
  CudaBatchEnv(const TaskParams& params, int num_worlds, uint64_t seed);
  ~CudaBatchEnv();
  CudaBatchEnv(const CudaBatchEnv&) = delete;
  CudaBatchEnv& operator=(const CudaBatchEnv&) = delete;

  int num_worlds() const;
  int stride() const;
  const TaskParams& params() const;
  uint64_t seed() const;

  // resets every world to episode 0 and writes the first observations (obs may be null); waits
  void reset(float* obs);
  // actions: device [2][stride]; out: device pointers (obs, reward, cost, done required)
  void step(const float* actions, const StepOutput& out);
  // writes the current observation of every world (no state change)
  void observe(float* obs) const;

  // waits for the queued work; throws std::runtime_error naming the failure if a layout failed
  void synchronize() const;
  // copies the device state into `state` (resized to this batch); waits
  void download(WorldState& state) const;
  // replaces the device state by `state` (same num_worlds, stride, buttons, hazards); waits
  void upload(const WorldState& state);
  // the CUDA stream the environment runs on (a cudaStream_t)
  void* stream() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ir2l::sim::cuda
