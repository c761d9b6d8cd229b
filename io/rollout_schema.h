// The rollout file schema (docs/HDF5.md): dataset names, the schema version and the errors a reader
// reports. Transition-major datasets with the DSRL/D4RL names plus this project's own.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace ir2l::io {

inline constexpr int64_t kRolloutSchemaVersion = 1;

// a user-facing, one-line error about a rollout file (exists, unwritable, wrong schema, ...)
struct RolloutError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// the observation layout (name, offset, size of each block) as a JSON array
std::string observation_layout_json();

}  // namespace ir2l::io
