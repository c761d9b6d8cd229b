#include "io/recorded_rollout.h"

#include <filesystem>

#include "io/h5.h"
#include "io/rollout_schema.h"

namespace ir2l::io {
namespace fs = std::filesystem;
namespace {

RolloutWriterOptions part_options(RolloutWriterOptions o, const std::string& part) {
  std::error_code ec;
  if (!o.overwrite && fs::exists(o.path, ec)) throw RolloutError(o.path + ": exists (refusing to overwrite)");
  o.path = part;
  o.overwrite = true;  // a .part file is what a killed recording left: replaced
  return o;
}

}  // namespace

RecordedRollout::RecordedRollout(const RolloutWriterOptions& options, const sim::TaskParams& task)
    : path_(options.path),
      part_(options.path + ".part"),
      writer_(std::make_unique<RolloutWriter>(part_options(options, part_))),
      scene_(task, options.num_worlds, options.max_episodes) {}

RecordedRollout::~RecordedRollout() {
  if (finished_) return;
  writer_.reset();
  std::error_code ec;
  fs::remove(part_, ec);
}

void RecordedRollout::begin(const float* obs, const sim::WorldState& state) {
  writer_->begin(obs, state);
  scene_.begin(state);
}

void RecordedRollout::record(const StepRecord& step, const sim::WorldState& state) {
  writer_->record(step);
  scene_.record(step.done, state);
}

void RecordedRollout::finish() {
  writer_->finish();
  if (scene_.rows() != writer_->committed_transitions())
    throw RolloutError(part_ + ": the scene has " + std::to_string(scene_.rows()) + " rows for " +
                       std::to_string(writer_->committed_transitions()) + " transitions");
  try {
    scene_.write(part_);
  } catch (const H5Error& e) {
    throw RolloutError(e.what());
  }
  std::error_code ec;
  fs::rename(part_, path_, ec);
  if (ec) throw RolloutError(path_ + ": cannot move the recorded file into place (" + ec.message() + ")");
  finished_ = true;
}

}  // namespace ir2l::io
