// RolloutWriter: records every transition of a batch of worlds into one HDF5 file (schema in
// docs/HDF5.md). The producer (the thread that steps the env, outside any parallel region) copies
// one step's arrays of the recorded worlds into a slot of a bounded queue and returns; one writer
// thread turns slots into transition-major rows, writes them and flushes. All HDF5 calls happen on
// the writer thread, except creating the file (constructor) and marking it complete (finish()).
//
// Crash safety: the file is created with the latest format and switched to SWMR write mode once
// every object exists, so it stays readable whatever happens to the process. Each flush first
// writes the rows and sets every dataset's extent to the committed count, H5Fflush, then updates the root
// attributes `committed_transitions` / `committed_episodes`, H5Fflush again. A killed writer
// leaves a file holding at least every completed flush; `complete` = 1 only after finish().
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "sim/batch_env.h"

namespace ir2l::io {

struct RolloutWriterOptions {
  std::string path;
  bool overwrite = false;          // false: refuse an existing file
  int compress = 0;                // 0: none; 1..9: shuffle + deflate at this level
  int flush_every = 1000;          // batch steps between flushes (> 0)
  int queue_slots = 4;             // bounded queue between producer and writer (>= 1)
  int num_worlds = 0;              // recorded worlds: 0 .. num_worlds-1 (<= stride)
  int stride = 0;                  // stride of the producer's arrays ([feature][stride])
  int episode_length = 1000;       // TaskParams::num_steps: a done at this length is a timeout
  int max_episodes = 0;            // > 0: a world is recorded until it completed this many episodes
  uint64_t seed = 0;               // the env seed (episodes/seed)
  std::string config_json = "{}";  // resolved rollout config (root attribute `config`)
  std::string git_revision = "unknown";
};

// one batch step, as the env and the policy left it; arrays [feature][stride]
struct StepRecord {
  const float* obs = nullptr;               // [92][stride] after the step (reset obs where done)
  const float* terminal_obs = nullptr;      // [92][stride] last obs of the ended episode, read where done
  const float* reward = nullptr;            // [stride]
  const float* cost = nullptr;              // [stride]
  const uint8_t* done = nullptr;            // [stride]
  const float* final_actions = nullptr;     // [2][stride] the executed action
  const float* policy_actions = nullptr;    // [2][stride]; null: = final_actions
  const float* instinct_actions = nullptr;  // [2][stride]; null: 0
  const float* modulation = nullptr;        // [stride]; null: 1
  // robot pose after the step (the pose of `obs`): [stride] each
  const double* x = nullptr;
  const double* y = nullptr;
  const double* yaw = nullptr;
};

class RolloutWriter {
 public:
  // creates the file (throws RolloutError naming it when it exists without overwrite or cannot be
  // written) with every dataset, and starts the writer thread
  explicit RolloutWriter(const RolloutWriterOptions& options);
  ~RolloutWriter();  // without finish(): stops the writer; the file keeps its committed part
  RolloutWriter(const RolloutWriter&) = delete;
  RolloutWriter& operator=(const RolloutWriter&) = delete;

  // the first observations and poses (right after reset), before the first record()
  void begin(const float* obs, const double* x, const double* y, const double* yaw);
  // begin() from the env's state
  void begin(const float* obs, const sim::WorldState& state) {
    begin(obs, state.x.data(), state.y.data(), state.yaw.data());
  }
  // copies one step into the queue (blocks while the queue is full); rethrows a writer error
  void record(const StepRecord& step);
  // drains the queue, flushes, closes and marks the file complete; rethrows a writer error
  void finish();

  // producer side: true once every world completed max_episodes (always false when unlimited)
  bool episodes_done() const;
  // written by the writer thread
  int64_t flushes() const;
  int64_t committed_transitions() const;
  int64_t committed_episodes() const;
  double bytes_written() const;    // uncompressed payload bytes handed to HDF5
  double writer_seconds() const;   // time the writer thread spent busy (not waiting)
  int64_t producer_waits() const;  // record() calls that found the queue full

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// StepRecord of a BatchEnv step: obs, terminal_obs, reward, cost, done of `out`, pose of `state`
inline StepRecord step_record(const sim::StepOutput& out, const float* final_actions, const sim::WorldState& state) {
  StepRecord r;
  r.obs = out.obs;
  r.terminal_obs = out.terminal_obs;
  r.reward = out.reward;
  r.cost = out.cost;
  r.done = out.done;
  r.final_actions = final_actions;
  r.x = state.x.data();
  r.y = state.y.data();
  r.yaw = state.yaw.data();
  return r;
}

}  // namespace ir2l::io
