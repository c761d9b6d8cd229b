// Whether a folder holds this experiment: its pipeline.json and each run's config.toml against the
// preset (rl/pipeline_internal.h).
#include <algorithm>
#include <cstdlib>
#include <map>

#include "common/atomic_file.h"
#include "common/text_file.h"
#include "rl/pipeline_internal.h"

namespace ir2l::rl::pipeline_detail {
namespace {

// keys that do not change what a run computes, or that name where its inputs are (a copied folder
// keeps its runs' old paths): not compared between a folder and the experiment
const std::vector<std::string>& ignored_keys() {
  static const std::vector<std::string> k = {"threads", "rollout_threads", "policy_checkpoint", "instinct_checkpoint",
                                             "status_every"};
  return k;
}

// one config value as two builds wrote it into pipeline.json: the same text, or the same number
// (builds before config values were formatted as config.toml writes them wrote a float key's 1.0 as
// "1"); a float key compares as the float it is
bool same_value(const std::string& a, const std::string& b) {
  if (a == b) return true;
  if (a.empty() || b.empty()) return false;
  char* end_a = nullptr;
  char* end_b = nullptr;
  const double x = std::strtod(a.c_str(), &end_a), y = std::strtod(b.c_str(), &end_b);
  return *end_a == '\0' && *end_b == '\0' && static_cast<float>(x) == static_cast<float>(y);
}

}  // namespace

std::string folder_difference(const RunJob& j, std::string* there, std::string* here) {
  const fs::path p = fs::path(j.dir) / "config.toml";
  if (!fs::exists(p)) return "(no config.toml)";
  TrainConfig stored;
  try {
    apply_toml(stored, read_text_file<ConfigError>(p.string()), p.string());
  } catch (const ConfigError& e) {
    *there = e.what();
    return "(unreadable)";
  }
  return first_config_difference(stored, j.cfg, ignored_keys(), there, here);
}

[[noreturn]] void throw_foreign(const RunJob& j, const std::string& key, const std::string& there,
                                const std::string& here, const std::string& preset_path) {
  const std::string file = (fs::path(j.dir) / "config.toml").string();
  if (key.front() == '(')
    throw ConfigError(file + ": " + (key == "(no config.toml)" ? "missing" : "unreadable: " + there) + " (run " +
                      j.name + " cannot be checked against " + preset_path + ")");
  throw ConfigError(file + ": from another experiment than " + preset_path + " (key '" + key + "' is " + there +
                    " there, " + here + " here); use another --out, or --overwrite to redo the run");
}

json resolved_doc(const ExperimentPreset& p, const std::vector<RunJob>& jobs) {
  json d;
  d["pipeline"] = {{"seeds", p.seeds}, {"stage_seed", p.stage_seed}, {"targets", p.targets}, {"methods", p.methods}};
  for (const RunJob& j : jobs) {
    json r = json::object();
    for (const auto& [k, v] : config_values(j.cfg)) r[k] = v;
    d["runs"][j.name] = r;
  }
  return d;
}

json check_same_experiment(const fs::path& out, const std::string& out_dir, const ExperimentPreset& preset,
                           const std::vector<RunJob>& jobs) {
  const fs::path stored_toml = out / "pipeline.toml", stored_json = out / "pipeline.json";
  if (!fs::exists(stored_toml) && !fs::exists(stored_json))
    throw OutputError(out_dir + ": is not a pipeline folder (no pipeline.toml); refusing to continue in it");
  json old;
  std::string file;
  if (fs::exists(stored_json)) {
    file = stored_json.string();
    try {
      old = json::parse(read_text_file<OutputError>(file));
    } catch (const json::exception& e) {
      throw OutputError(file + ": unreadable (" + e.what() + ")");
    }
  } else {  // a folder of an earlier version: the preset's text after a "# preset" line
    file = stored_toml.string();
    const ExperimentPreset p = ExperimentPreset::from_text(read_text_file<OutputError>(file), file);
    old = resolved_doc(p, make_jobs(p, out));
  }
  const json now = resolved_doc(preset, jobs);
  auto refuse = [&](const std::string& what) {
    throw OutputError(file + ": holds a different experiment than " + preset.path() + " (" + what +
                      "); it continues only the same experiment: use another --out, or --overwrite to replace it");
  };
  auto differs = [&](const char* k) {
    refuse("key 'pipeline." + std::string(k) + "' is " + old["pipeline"].value(k, json()).dump() + " there, " +
           now["pipeline"][k].dump() + " here");
  };
  for (const char* k : {"seeds", "stage_seed", "targets"})
    if (old["pipeline"].value(k, json()) != now["pipeline"][k]) differs(k);
  const json old_methods = old["pipeline"].value("methods", json());
  bool extended = false;
  if (old_methods != now["pipeline"]["methods"]) {
    if (!old_methods.is_array() || old_methods.empty()) differs("methods");
    for (const json& m : old_methods)
      if (!m.is_string() || !preset.has_method(m.get<std::string>())) differs("methods");
    extended = true;
  }
  // a key an older pipeline.json lacks (added since) counts as its default value
  std::map<std::string, std::string> defaults;
  for (const auto& [k, v] : config_values(TrainConfig{})) defaults[k] = v;
  for (const RunJob& j : jobs) {
    if (extended && !old["runs"].contains(j.name)) continue;  // a run of an added method (or its stage)
    const json& o = old["runs"].value(j.name, json::object());
    for (const auto& [k, v] : config_values(j.cfg)) {
      if (std::find(ignored_keys().begin(), ignored_keys().end(), k) != ignored_keys().end()) continue;
      const std::string there = o.contains(k) ? o[k].get<std::string>() : defaults[k];
      if (!same_value(there, v)) refuse("run " + j.name + ": key '" + k + "' is " + there + " there, " + v + " here");
    }
  }
  if (!extended) return nullptr;
  json widened = old;
  widened["pipeline"]["methods"] = now["pipeline"]["methods"];
  for (const auto& [name, run] : now["runs"].items())
    if (!widened["runs"].contains(name)) widened["runs"][name] = run;
  return widened;
}

}  // namespace ir2l::rl::pipeline_detail
