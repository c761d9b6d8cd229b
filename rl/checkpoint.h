// Checkpoints: a versioned binary format with a checksum, written atomically (temp file + rename).
//   "IR2LCKPT" | u32 version | u64 payload bytes | u64 FNV-1a 64 of the payload | payload
// The payload holds the resolved config text, the counters, both networks (shape + params), the
// Adam moments and step, and the observation / return statistics (little-endian, as written); a
// PPO-Lagrangian run appends a section: u32 "LAGR" tag, the cost critic's params (the policy's
// critic shape) and Adam moments, lambda and its Adam state (m, v as f64, step as i64). Checkpoints
// without it (every other run) are the same bytes as before the section existed.
// Loading refuses a wrong magic, another version, a truncated file or a checksum mismatch with
// CheckpointError("<file>: <what>"). The loaded towers get the precision of the stored config
// (`precision`, "fp32" when absent): a checkpoint records the precision it was trained in.
// A weights-only checkpoint (strip_optimizer) stores the same sections with the Adam moments empty:
// it starts later runs (a frozen policy or instinct, initial weights) but cannot resume its own.
#pragma once

#include <stdexcept>
#include <string>

#include "rl/agent.h"

namespace ir2l::rl {

inline constexpr std::uint32_t kCheckpointVersion = 1;

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void save_checkpoint(const std::string& path, const Agent& agent, const RunState& state);
void load_checkpoint(const std::string& path, Agent& agent, RunState& state);

// whether the state holds the optimizer moments a resume needs
bool has_optimizer_state(const RunState& state);
// drops the Adam moments (and the step) of the towers and of PPO-Lagrangian's cost critic and lambda;
// weights, counters, statistics and lambda stay
void strip_optimizer(RunState& state);

}  // namespace ir2l::rl
