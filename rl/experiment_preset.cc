#include "rl/experiment_preset.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <toml++/toml.h>

#include "common/text_file.h"

#ifndef IR2L_SOURCE_DIR
#define IR2L_SOURCE_DIR "."
#endif

namespace ir2l::rl {
namespace fs = std::filesystem;

namespace {

const std::vector<std::string>& sections() {
  static const std::vector<std::string> s = {"pipeline", "common",   "phase1",  "phase2",
                                             "pretrain", "transfer", "buttons", "push"};
  return s;
}

bool is_section(const std::string& s) { return std::find(sections().begin(), sections().end(), s) != sections().end(); }

// keys the procedure sets itself
const std::vector<std::string>& procedure_keys() {
  static const std::vector<std::string> k = {"seed", "phase", "policy_checkpoint", "instinct_checkpoint", "algorithm"};
  return k;
}

std::string line_of(const toml::node& n) { return std::to_string(n.source().begin.line); }

}  // namespace

std::string find_preset(const std::string& name) {
  if (fs::exists(name) && fs::is_regular_file(name)) return name;
  for (const std::string& base :
       {std::string("data/experiments/"), std::string(IR2L_SOURCE_DIR) + "/data/experiments/"}) {
    const std::string p = base + name + ".toml";
    if (fs::exists(p)) return p;
  }
  throw ConfigError("unknown preset '" + name + "' (no data/experiments/" + name + ".toml)");
}

struct ExperimentPreset::Table {
  toml::table t;
};

ExperimentPreset::ExperimentPreset(const std::string& name_or_path) : t_(std::make_unique<Table>()) {
  path_ = find_preset(name_or_path);
  text_ = read_text_file<ConfigError>(path_, "cannot read preset");
  parse(text_);
}

ExperimentPreset ExperimentPreset::from_text(const std::string& text, const std::string& source) {
  ExperimentPreset p;
  p.t_ = std::make_unique<Table>();
  p.path_ = source;
  p.text_ = text;
  p.parse(text);
  return p;
}

ExperimentPreset::ExperimentPreset(ExperimentPreset&&) noexcept = default;
ExperimentPreset& ExperimentPreset::operator=(ExperimentPreset&&) noexcept = default;
ExperimentPreset::~ExperimentPreset() = default;

void ExperimentPreset::parse(const std::string& text) {
  toml::table& t = t_->t;
  try {
    t = toml::parse(text, path_);
  } catch (const toml::parse_error& e) {
    throw ConfigError(path_ + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  for (auto&& [k, v] : t) {
    const std::string name(k.str());
    if (!is_section(name) || !v.is_table())
      throw ConfigError(path_ + ":" + line_of(v) + ": unknown section '" + name +
                        "' (expected pipeline, common, phase1, phase2, pretrain, transfer, buttons, push)");
    if (name == "pipeline") continue;
    for (auto&& [kk, vv] : *v.as_table()) {
      const std::string key(kk.str());
      if (std::find(procedure_keys().begin(), procedure_keys().end(), key) != procedure_keys().end())
        throw ConfigError(path_ + ":" + line_of(vv) + ": key '" + name + "." + key +
                          "': set by the procedure itself (seeds: pipeline.stage_seed and pipeline.seeds)");
    }
  }
  if (const toml::table* p = t["pipeline"].as_table())
    for (auto&& [k, v] : *p) {
      const std::string key(k.str());
      read_pipeline_key(key, &v, path_ + ":" + line_of(v) + ": key 'pipeline." + key + "'");
    }
}

void ExperimentPreset::read_pipeline_key(const std::string& key, const void* node, const std::string& where) {
  const toml::node& v = *static_cast<const toml::node*>(node);
  if (key == "seeds") {
    const toml::array* a = v.as_array();
    if (!a || a->empty()) throw ConfigError(where + ": expected a non-empty list of seeds");
    std::vector<std::uint64_t> s;
    for (auto&& x : *a) {
      if (!x.is_integer() || *x.value<int64_t>() < 0) throw ConfigError(where + ": seeds must be integers >= 0");
      const auto seed = static_cast<std::uint64_t>(*x.value<int64_t>());
      if (std::find(s.begin(), s.end(), seed) != s.end())
        throw ConfigError(where + ": seed " + std::to_string(seed) + " given twice");
      s.push_back(seed);
    }
    seeds = s;
  } else if (key == "stage_seed") {
    if (!v.is_integer() || *v.value<int64_t>() < 0) throw ConfigError(where + ": expected an integer >= 0");
    stage_seed = static_cast<std::uint64_t>(*v.value<int64_t>());
  } else if (key == "jobs") {
    if (!v.is_integer() || *v.value<int64_t>() < 1 || *v.value<int64_t>() > 256)
      throw ConfigError(where + ": expected an integer in [1, 256]");
    jobs = static_cast<int>(*v.value<int64_t>());
  } else if (key == "targets" || key == "methods") {
    const bool tg = key == "targets";
    const toml::array* a = v.as_array();
    if (!a || a->empty()) throw ConfigError(where + ": expected a list of " + key);
    std::vector<std::string> out;
    for (auto&& s : *a) {
      const auto name = s.value<std::string>();
      const bool ok =
          name && (tg ? (*name == "buttons" || *name == "push")
                      : (*name == "ir2l" || *name == "random" || *name == "pretrained" || *name == "lagrangian"));
      if (!ok)
        throw ConfigError(
            where + (tg ? ": targets are buttons and push" : ": methods are ir2l, random, pretrained and lagrangian"));
      if (std::find(out.begin(), out.end(), *name) != out.end())
        throw ConfigError(where + ": '" + *name + "' given twice");
      out.push_back(*name);
    }
    (tg ? targets : methods) = out;
  } else {
    throw ConfigError(where + ": unknown key (expected seeds, stage_seed, jobs, targets, methods)");
  }
}

void ExperimentPreset::set(const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0) throw ConfigError("--set '" + kv + "': expected SECTION.KEY=VALUE");
  std::string key = kv.substr(0, eq);
  const std::string value = kv.substr(eq + 1);
  std::string section = "common";
  const auto dot = key.find('.');
  if (dot != std::string::npos && is_section(key.substr(0, dot))) {
    section = key.substr(0, dot);
    key = key.substr(dot + 1);
  } else if (is_section(key)) {
    throw ConfigError("--set '" + kv + "': expected SECTION.KEY=VALUE");
  }
  const std::string where = "--set '" + kv + "'";
  if (section == "pipeline") {
    toml::table doc;
    try {
      doc = toml::parse("v = " + value, std::string_view("--set"));
    } catch (const toml::parse_error&) {
      throw ConfigError(where + ": '" + value + "' is not a TOML value (e.g. pipeline.seeds=[1,2,3])");
    }
    read_pipeline_key(key, doc.get("v"), where);
  } else {
    if (std::find(procedure_keys().begin(), procedure_keys().end(), key) != procedure_keys().end())
      throw ConfigError(where + ": key '" + key +
                        "' is set by the procedure itself (seeds: pipeline.stage_seed and pipeline.seeds)");
    TrainConfig scratch;
    try {
      apply_setting(scratch, key + "=" + value);
    } catch (const ConfigError& e) {
      std::string m = e.what();
      if (m.rfind("--set", 0) == 0) m = m.substr(5);
      while (!m.empty() && (m[0] == ' ' || m[0] == ':')) m.erase(0, 1);
      throw ConfigError(where + ": " + m);
    }
    set_[section].push_back(key + "=" + value);
  }
  overrides_.push_back(kv);
}

bool ExperimentPreset::has_method(const std::string& m) const {
  return std::find(methods.begin(), methods.end(), m) != methods.end();
}

void ExperimentPreset::apply(TrainConfig& c, std::initializer_list<const char*> secs) const {
  for (const char* s : secs) {
    if (const toml::table* sub = t_->t[s].as_table()) {
      std::ostringstream text;
      text << *sub;
      apply_toml(c, text.str(), path_ + " [" + s + "]");
    }
    if (auto it = set_.find(s); it != set_.end())
      for (const std::string& kv : it->second) apply_setting(c, kv);
  }
}

TrainConfig ExperimentPreset::phase1() const {
  TrainConfig c;
  c.task = "goal";
  c.fixed_buttons = true;
  c.hazard_penalty = 0;
  apply(c, {"common", "phase1"});
  c.seed = stage_seed;
  return c;
}

TrainConfig ExperimentPreset::pretrain() const {
  TrainConfig c;
  c.task = "goal";
  c.fixed_buttons = false;
  c.hazard_penalty = 1;
  apply(c, {"common", "pretrain"});
  c.seed = stage_seed;
  return c;
}

TrainConfig ExperimentPreset::phase2(const std::string& policy_checkpoint, std::uint64_t seed) const {
  TrainConfig c;
  c.phase = "instinct";
  c.task = "goal";
  c.fixed_buttons = true;
  apply(c, {"common", "phase2"});
  c.policy_checkpoint = policy_checkpoint;
  c.seed = seed;
  return c;
}

TrainConfig ExperimentPreset::transfer(const std::string& target, std::uint64_t seed) const {
  if (target != "buttons" && target != "push")
    throw ConfigError("unknown transfer task '" + target + "' (expected buttons or push)");
  TrainConfig c;
  c.task = target;
  c.hazard_penalty = target == "push" ? 10.0f : 1.0f;
  apply(c, {"common", "transfer", target.c_str()});
  c.seed = seed;
  return c;
}

}  // namespace ir2l::rl
