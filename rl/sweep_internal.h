// The parts of `ir2l sweep` (rl/sweep.h) shared by its files: rl/sweep_spec.cc (the spec: grid and
// random points, trials, sweep files, shards), rl/sweep_table.cc (sweep.csv from the run folders),
// rl/sweep_session.cc (the jobs and the folder: SweepSession, run_sweep), rl/sweep_merge.cc (shard
// folders into one). Not for use outside them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rl/experiment_preset.h"
#include "rl/sweep.h"
#include "rl/train_config.h"

namespace ir2l::rl::sweep_detail {
namespace fs = std::filesystem;
using nlohmann::json;

inline constexpr int kFormat = 1;  // sweep.json's "format"

json read_json(const fs::path& p);
void write_atomic(const fs::path& p, const std::string& text);
std::string trim(const std::string& s);
std::vector<std::string> split(const std::string& s, char sep);
std::string fmt(double v);  // %.10g
bool is_empty_dir(const fs::path& p);

// ---- the preset (rl/experiment_preset.h): a sweep uses [pipeline].stage_seed, [common], [phase1],
// [phase2], [transfer] and the target's section
using SweepPreset = ExperimentPreset;
TrainConfig phase1_config(const SweepPreset& p);
TrainConfig phase2_config(const SweepPreset& p, const fs::path& out, const SweepTrial& t);
// keys that Phase 2 never reads but the transfer run does: a trial applies them to its transfer run
bool transfer_only(const std::string& key);
// the transfer to `target` (buttons | push) from `instinct` ("" for the random baseline)
TrainConfig transfer_config(const SweepPreset& p, std::uint64_t seed, const std::string& instinct,
                            const std::string& target);
// a trial's transfer run: with the trial's transfer-only settings
TrainConfig trial_transfer_config(const SweepPreset& p, const SweepTrial& t, const std::string& instinct,
                                  const std::string& target);

// ---- the spec
struct Spec {
  std::vector<std::string> keys;
  std::vector<SweepTrial> trials;  // the full list (before sharding)
  json doc;                        // sweep.json
};
Spec make_spec(const SweepOptions& opt, const SweepPreset& preset);
// the comparable part of a sweep.json (no preset path, no shard, no merge provenance)
json identity(json d);
// the first field in which two sweep.json differ
std::string spec_difference(const json& a, const json& b);

// ---- results, always read from the run folders
struct EvalFigures {
  double collisions = 0, median = 0, mean = 0, cost = 0, wall = 0;
};
EvalFigures figures(const fs::path& run);
SweepTable table_of(const fs::path& dir, const json& doc);
std::string csv_text(const fs::path& dir, const json& doc);

}  // namespace ir2l::rl::sweep_detail
