// A small reader of rollout files: checks the schema version and knows which part is committed
// (a file left by a killed writer is read up to its last flush).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "io/rollout_schema.h"

namespace ir2l::io {

class RolloutFile {
 public:
  ~RolloutFile();
  RolloutFile(RolloutFile&&) noexcept;
  RolloutFile& operator=(RolloutFile&&) noexcept;

  int64_t schema_version() const { return schema_version_; }
  bool complete() const { return complete_; }
  // transitions / episodes of the last completed flush (what a reader may trust)
  int64_t num_transitions() const { return transitions_; }
  int64_t num_episodes() const { return episodes_; }
  // true when the file was still open for writing (a killed writer) and was opened in SWMR read mode
  bool opened_swmr() const { return swmr_; }
  std::string config() const;
  std::string git_revision() const;
  std::string observation_layout() const;

  // the committed rows of a dataset ("observations", "episodes/return", ...), row-major; the
  // per-episode datasets of the scene ("scene/episodes/hazards", ...) whole
  std::vector<float> read_float(const std::string& name) const;
  std::vector<double> read_double(const std::string& name) const;
  std::vector<int32_t> read_int32(const std::string& name) const;
  std::vector<int64_t> read_int64(const std::string& name) const;
  std::vector<uint8_t> read_uint8(const std::string& name) const;  // also the bool datasets
  std::vector<uint64_t> read_uint64(const std::string& name) const;
  // the stored shape (rows may exceed the committed count in a killed writer's file)
  std::vector<uint64_t> shape(const std::string& name) const;

 private:
  friend RolloutFile open_rollout(const std::string& path);
  struct Impl;
  RolloutFile();
  std::unique_ptr<Impl> impl_;
  int64_t schema_version_ = 0, transitions_ = 0, episodes_ = 0;
  bool complete_ = false, swmr_ = false;
};

// opens a rollout file; throws RolloutError (one line, naming the file) when it cannot be opened,
// is not a rollout file or has another schema version
RolloutFile open_rollout(const std::string& path);

}  // namespace ir2l::io
