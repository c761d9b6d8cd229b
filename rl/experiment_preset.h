// An experiment preset (data/experiments/*.toml), read once for `ir2l pipeline` (rl/pipeline.h) and
// `ir2l sweep` (rl/sweep.h): the [pipeline] keys (seeds, stage_seed, jobs, targets, methods, all
// checked) and the run sections [common], [phase1], [phase2], [pretrain], [transfer], [buttons],
// [push]. Each stage's config is built the same way for both commands: the stage's defaults, then
// the sections in order (a `--set` override right after the section it names), then what the
// procedure sets itself — the seed and the checkpoint a stage starts from. A section may not set
// those keys (seed, phase, policy_checkpoint, instinct_checkpoint): the preset is refused naming the
// key and its line.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "rl/train_config.h"

namespace ir2l::rl {

// the file a preset name refers to: NAME itself if it is a file, else data/experiments/NAME.toml
// (in the working folder, then the source tree); ConfigError if none
std::string find_preset(const std::string& name);

class ExperimentPreset {
 public:
  // a preset name (data/experiments/NAME.toml, see find_preset) or a file; ConfigError naming the
  // file and line of what is wrong
  explicit ExperimentPreset(const std::string& name_or_path);
  // the same from text; `source` names it in errors and is path()
  static ExperimentPreset from_text(const std::string& text, const std::string& source);
  ExperimentPreset(ExperimentPreset&&) noexcept;
  ExperimentPreset& operator=(ExperimentPreset&&) noexcept;
  ~ExperimentPreset();

  // one override "SECTION.KEY=VALUE" as if the preset's [SECTION] said KEY = VALUE: SECTION is one
  // of pipeline, common, phase1, phase2, pretrain, transfer, buttons, push; a key without one of
  // these goes to [common] (`--set ppo.lr=3e-4` = `--set common.ppo.lr=3e-4`). Checked at once:
  // ConfigError naming the override.
  void set(const std::string& key_equals_value);
  const std::vector<std::string>& overrides() const { return overrides_; }

  const std::string& path() const { return path_; }
  const std::string& text() const { return text_; }  // the file's text

  // [pipeline]
  std::vector<std::uint64_t> seeds{1, 2, 3};
  std::uint64_t stage_seed = 1000;
  int jobs = 0;  // 0: the preset names none
  std::vector<std::string> targets{"buttons", "push"};
  std::vector<std::string> methods{"ir2l", "random", "pretrained"};
  // "lagrangian": PPO-Lagrangian from scratch (rl/lagrangian.h), the hazard as a cost, not a penalty
  bool has_method(const std::string& m) const;

  // the stages' configs (not validated: a checkpoint they name may not exist yet)
  TrainConfig phase1() const;    // Task Goal, fixed buttons, no hazard penalty; seed stage_seed
  TrainConfig pretrain() const;  // Task Goal, random buttons, H_t = 1; seed stage_seed
  // Phase 2 from the frozen policy in `policy_checkpoint` with `seed`
  TrainConfig phase2(const std::string& policy_checkpoint, std::uint64_t seed) const;
  // a transfer run to `target` (buttons | push) with H_t of docs/MODEL.md §6 (1 Buttons, 10 Push)
  // unless the preset sets it; no checkpoint (the random method)
  TrainConfig transfer(const std::string& target, std::uint64_t seed) const;

 private:
  ExperimentPreset() = default;
  void parse(const std::string& text);
  void read_pipeline_key(const std::string& key, const void* node, const std::string& where);
  void apply(TrainConfig& c, std::initializer_list<const char*> sections) const;
  struct Table;
  std::string path_, text_;
  std::unique_ptr<Table> t_;
  std::vector<std::string> overrides_;
  std::map<std::string, std::vector<std::string>> set_;  // section -> "key=value" overrides
};

}  // namespace ir2l::rl
