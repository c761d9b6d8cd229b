// What `ir2l train` and `ir2l pipeline` record beside a run's progress.csv (docs/HDF5.md):
//   metrics.h5            every update's progress row (io/metrics_writer.h), kept consistent with
//                         progress.csv on resume
//   rollouts/update_NNNN.h5  the training rollout of every K-th update (1, K+1, 2K+1, ...), the
//                         rollout schema with policy/instinct actions, modulation and the scene
//   eval_episode.h5       one deterministic evaluation episode of the final agent (Figure 8)
// The rl side sees only rl::TrainObserver / rl::RolloutObserver: rl does not depend on io.
#pragma once

#include <memory>
#include <string>

#include "io/metrics_writer.h"
#include "io/recorded_rollout.h"
#include "rl/trainer.h"

namespace ir2l::apps {

struct RecordOptions {
  int record_every = 0;   // > 0: record the rollout of updates 1, K+1, 2K+1, ...
  int record_worlds = 0;  // recorded worlds of a rollout (0: all)
  std::string git_revision = "unknown";
};

// a rollout's env steps into one rollout file (with its scene)
class StepRecorder : public rl::RolloutObserver {
 public:
  // config: JSON object stored in the file's `config` attribute (the task preset is added)
  StepRecorder(std::string path, int worlds, std::string config_json, std::string git_revision);
  ~StepRecorder() override;
  void begin(const sim::BatchEnv& env, const float* obs) override;
  void step(const rl::RolloutStepView& view) override;
  void end() override;

 private:
  std::string path_, config_json_, git_;
  int worlds_;
  std::unique_ptr<io::RecordedRollout> file_;
  AlignedVector<float> final_, policy_, instinct_, modulation_;  // [2][stride] / [stride]
};

// metrics.h5 for every update, and rollout files on request
class RunRecorder : public rl::TrainObserver {
 public:
  explicit RunRecorder(RecordOptions options);
  ~RunRecorder() override;
  void start(const std::string& run_dir, int done_updates) override;
  rl::RolloutObserver* rollout_observer(int update) override;
  void update_done(int update, const std::vector<double>& row) override;

 private:
  RecordOptions opt_;
  std::string dir_, config_text_;
  std::unique_ptr<io::MetricsWriter> metrics_;
  std::unique_ptr<StepRecorder> rollout_;
};

// the path of update u's recorded rollout in a run folder
std::string recorded_rollout_path(const std::string& run_dir, int update);

// records episode 0 of a finished run's final evaluation (checkpoint.bin, same layout and rule:
// policy mean, instinct mean on the current action) into `out_path` (replaced if present)
void record_eval_episode(const std::string& run_dir, const std::string& out_path, const std::string& git_revision);

}  // namespace ir2l::apps
