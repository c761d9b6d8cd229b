// The experiment's runs from its preset, their checks, and the --only / --shard selection
// (rl/pipeline_internal.h).
#include <algorithm>
#include <sstream>
#include <thread>

#include "rl/pipeline_internal.h"
#include "rl/sweep.h"

namespace ir2l::rl::pipeline_detail {

std::vector<RunJob> make_jobs(const ExperimentPreset& preset, const fs::path& out) {
  std::vector<RunJob> jobs;
  auto add = [&](RunJob j) {
    jobs.push_back(std::move(j));
    return static_cast<int>(jobs.size() - 1);
  };
  auto stage = [&](const char* name, TrainConfig cfg, const char* reads) {
    RunJob j;
    j.name = j.selector = name;
    j.dir = (out / name).string();
    j.cfg = std::move(cfg);
    j.reads = reads;
    return j;
  };
  int phase1 = -1, phase2 = -1, pretrain = -1;
  if (preset.has_method("ir2l")) phase1 = add(stage("phase1", preset.phase1(), "best.bin"));
  if (preset.has_method("pretrained")) pretrain = add(stage("pretrain", preset.pretrain(), "checkpoint.bin"));
  if (preset.has_method("ir2l")) {
    RunJob j =
        stage("phase2", preset.phase2((out / "phase1" / "best.bin").string(), preset.stage_seed + 1), "checkpoint.bin");
    j.deps = {phase1};
    phase2 = add(std::move(j));
  }
  for (std::uint64_t seed : preset.seeds)
    for (const std::string& target : preset.targets)
      for (const std::string& method : preset.methods) {
        RunJob j;
        j.method = method;
        j.target = target;
        j.seed = seed;
        j.name = target + "/" + method + "/seed" + std::to_string(seed);
        j.selector = "transfer:" + method + ":" + target + ":" + std::to_string(seed);
        j.dir = (out / target / method / ("seed" + std::to_string(seed))).string();
        j.cfg = preset.transfer(target, seed);
        if (method == "ir2l") {
          j.cfg.instinct_checkpoint = (out / "phase2" / "checkpoint.bin").string();
          j.deps = {phase2};
        } else if (method == "pretrained") {
          j.cfg.policy_checkpoint = (out / "pretrain" / "checkpoint.bin").string();
          j.deps = {pretrain};
        } else if (method == "lagrangian") {
          // from scratch like random; the hazard is the constraint's cost, not a reward penalty
          j.cfg.algorithm = "ppo_lagrangian";
          j.cfg.hazard_penalty = 0;
        }
        add(std::move(j));
      }
  return jobs;
}

void validate_jobs(std::vector<RunJob>& jobs, const std::string& preset_path) {
  for (RunJob& j : jobs) {
    TrainConfig c = j.cfg;
    if (!j.deps.empty()) {
      if (c.trains_instinct())
        c.policy_checkpoint = "pending";
      else
        c.policy_checkpoint.clear(), c.instinct_checkpoint.clear();
    }
    try {
      validate(c);
    } catch (const ConfigError& e) {
      throw ConfigError(preset_path + ": run " + j.name + ": " + e.what());
    }
  }
}

void select_jobs(std::vector<RunJob>& jobs, const PipelineOptions& opt, const ExperimentPreset& preset) {
  const bool all = opt.only.empty() && opt.shard.empty();
  if (all) {
    for (RunJob& j : jobs) j.selected = true;
    return;
  }
  std::vector<std::string> selectors;
  for (const std::string& s : opt.only) {
    std::stringstream ss(s);
    for (std::string part; std::getline(ss, part, ',');)
      if (!part.empty()) selectors.push_back(part);
  }
  if (!opt.only.empty() && selectors.empty()) throw ConfigError("--only: no stage given");
  if (opt.only.empty()) selectors.push_back("transfer");  // --shard alone: the transfer runs
  for (const std::string& s : selectors) {
    std::vector<std::string> parts;
    std::stringstream ss(s);
    for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
    if (s.back() == ':') parts.push_back("");
    const std::string head = parts.empty() ? "" : parts[0];
    bool matched = false;
    if (head == "phase1" || head == "phase2" || head == "pretrain" || head == "stages") {
      if (parts.size() != 1) throw ConfigError("--only '" + s + "': a stage takes no ':' parts");
      for (RunJob& j : jobs)
        if (j.method.empty() && (head == "stages" || j.name == head)) j.selected = matched = true;
    } else if (head == "transfer") {
      if (parts.size() > 4) throw ConfigError("--only '" + s + "': expected transfer[:METHOD[:TARGET[:SEED]]]");
      auto fits = [&](std::size_t i, const std::string& v) {
        return parts.size() <= i || parts[i] == "*" || parts[i] == v;
      };
      for (std::size_t i = 1; i < parts.size(); ++i)
        if (parts[i].empty()) throw ConfigError("--only '" + s + "': empty part");
      for (RunJob& j : jobs)
        if (!j.method.empty() && fits(1, j.method) && fits(2, j.target) && fits(3, std::to_string(j.seed)))
          j.selected = matched = true;
    } else {
      throw ConfigError("--only '" + s + "': unknown stage (expected " + pipeline_selectors_help() + ")");
    }
    if (!matched) {
      std::string seeds;
      for (std::uint64_t k : preset.seeds) {
        if (!seeds.empty()) seeds += ',';
        seeds += std::to_string(k);
      }
      throw ConfigError("--only '" + s + "': no such run in " + preset.path() + " (methods and targets of " +
                        "[pipeline], seeds " + seeds + ")");
    }
  }
  if (!opt.shard.empty()) {
    const auto [k, n] = parse_shard(opt.shard);
    int i = 0;
    for (RunJob& j : jobs)
      if (j.selected && !j.method.empty()) j.selected = (i++ % n) == k - 1;
    if (i == 0) throw ConfigError("--shard " + opt.shard + ": the selection holds no transfer run to shard");
  }
}

int default_jobs(const PipelineOptions& opt, const ExperimentPreset& preset, const std::vector<RunJob>& jobs) {
  if (opt.jobs < 0 || opt.jobs > 256)
    throw ConfigError("--jobs: expected an integer in [1, 256] (got " + std::to_string(opt.jobs) + ")");
  if (opt.threads < 0)
    throw ConfigError("--threads: expected an integer >= 0 (got " + std::to_string(opt.threads) + ")");
  if (opt.jobs > 0) return opt.jobs;
  if (preset.jobs > 0) return preset.jobs;
  int tpr = 1;
  for (const RunJob& j : jobs) tpr = std::max(tpr, j.cfg.threads);
  const int cores = opt.threads > 0 ? opt.threads : static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, cores / tpr);
}

bool finished(const RunJob& j) { return fs::exists(fs::path(j.dir) / "final_eval.json"); }

}  // namespace ir2l::rl::pipeline_detail
