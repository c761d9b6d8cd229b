// One rollout file with its scene: a RolloutWriter (the schema of docs/HDF5.md, unchanged) and a
// SceneRecorder fed the same steps. The file is written as `<path>.part` and renamed to `<path>`
// once complete (rollout finished, group `scene` added), so `<path>` never holds a partial file;
// a process killed meanwhile leaves only the `.part` file (readable up to its last flush, as any
// rollout file). Used for the training rollouts recorded every K updates, the evaluation episode
// of Figure 8 (apps/run_recorder.h) and `ir2l rollout --out F --scene` (apps/rollout_loop.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "io/rollout_writer.h"
#include "io/scene_recorder.h"

namespace ir2l::io {

class RecordedRollout {
 public:
  // options.path is the final name; an existing file there is refused unless options.overwrite
  RecordedRollout(const RolloutWriterOptions& options, const sim::TaskParams& task);
  ~RecordedRollout();  // without finish(): the .part file is removed
  RecordedRollout(const RecordedRollout&) = delete;
  RecordedRollout& operator=(const RecordedRollout&) = delete;

  void begin(const float* obs, const sim::WorldState& state);
  // one batch step (see RolloutWriter::record) and the env's state after it
  void record(const StepRecord& step, const sim::WorldState& state);
  // finishes the rollout, adds the scene and renames the file into place
  void finish();

  bool episodes_done() const { return writer_->episodes_done(); }
  std::int64_t committed_transitions() const { return writer_->committed_transitions(); }
  const std::string& path() const { return path_; }
  const RolloutWriter& writer() const { return *writer_; }  // its statistics (flushes, bytes, ...)

 private:
  std::string path_, part_;
  std::unique_ptr<RolloutWriter> writer_;
  SceneRecorder scene_;
  bool finished_ = false;
};

}  // namespace ir2l::io
