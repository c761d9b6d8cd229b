// The whole experiment of SPEC §8 from one preset (data/experiments/*.toml):
//   phase1   policy on Task Goal (fixed buttons, no hazard penalty)            -> phase1/best.bin
//   phase2   instinct on Task Goal with the frozen Phase-1 policy, reward r_I  -> phase2/checkpoint.bin
//   pretrain policy on Task Goal (random buttons) with r~ − H_t·h (H_t = 1)     -> pretrain/checkpoint.bin
//   per target (buttons, push) and seed: ir2l (random policy + frozen instinct), random (policy
//   alone), pretrained (policy from pretrain), reward r* with the target's H_t.
// Independent runs go to `jobs` worker threads (each run single-threaded unless the preset says
// otherwise); a run folder with final_eval.json is reused, one with a checkpoint is resumed.
// Writes DIR/summary.json (per method and target: cumulative training collisions, final evaluation
// reward mean/median/quartiles over all evaluation episodes of all seeds, evaluation collisions,
// wall time).
#pragma once

#include <string>

namespace ir2l::rl {

struct PipelineOptions {
  std::string preset;  // a name (data/experiments/NAME.toml) or a file path
  std::string out_dir;
  bool overwrite = false;
  bool resume = false;
  std::string git_revision = "unknown";
};

// the file a preset name refers to (searched in ./data/experiments and the source tree)
std::string find_preset(const std::string& name);

void run_pipeline(const PipelineOptions& opt);

}  // namespace ir2l::rl
