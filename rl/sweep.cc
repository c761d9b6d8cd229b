#include "rl/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>
#include <toml++/toml.h>

#include "common/atomic_file.h"
#include "common/text_file.h"
#include "rl/job_pool.h"
#include "rl/evaluate.h"
#include "rl/overall_progress.h"
#include "rl/pipeline.h"
#include "rl/train_config.h"
#include "rl/trainer.h"

namespace ir2l::rl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kFormat = 1;

json read_json(const fs::path& p) { return json::parse(read_text_file<std::runtime_error>(p.string())); }

void write_atomic(const fs::path& p, const std::string& text) {
  AtomicFile f(p.string(), true);
  f.stream() << text;
  f.commit();
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s) {
    if (ch == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(cur);
  return out;
}

// ---- the preset: the pipeline's sections, of which a sweep uses common, phase1, phase2, transfer, buttons
class SweepPreset {
 public:
  explicit SweepPreset(const std::string& name) : path_(find_preset(name)) {
    text_ = read_text_file<std::runtime_error>(path_);
    try {
      t_ = toml::parse(text_, path_);
    } catch (const toml::parse_error& e) {
      throw ConfigError(path_ + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
    }
    static const std::vector<std::string> known = {"pipeline", "common",   "phase1",  "phase2",
                                                   "pretrain", "transfer", "buttons", "push"};
    for (auto&& [k, v] : t_)
      if (std::find(known.begin(), known.end(), std::string(k.str())) == known.end() || !v.is_table())
        throw ConfigError(path_ + ":" + std::to_string(v.source().begin.line) + ": unknown section '" +
                          std::string(k.str()) + "'");
    if (auto s = t_["pipeline"]["stage_seed"].value<int64_t>()) {
      if (*s < 0) throw ConfigError(path_ + ": pipeline.stage_seed must be >= 0");
      stage_seed = static_cast<std::uint64_t>(*s);
    }
  }
  void apply(TrainConfig& c, std::initializer_list<const char*> sections) const {
    for (const char* s : sections)
      if (const toml::table* sub = t_[s].as_table()) {
        std::ostringstream text;
        text << *sub;
        apply_toml(c, text.str(), path_ + " [" + s + "]");
      }
  }
  const std::string& path() const { return path_; }
  const std::string& text() const { return text_; }
  std::uint64_t stage_seed = 1000;

 private:
  std::string path_, text_;
  toml::table t_;
};

TrainConfig phase1_config(const SweepPreset& p, const fs::path& out) {
  (void)out;
  TrainConfig c;
  c.task = "goal";
  c.fixed_buttons = true;
  c.hazard_penalty = 0;
  p.apply(c, {"common", "phase1"});
  c.seed = p.stage_seed;
  return c;
}

TrainConfig phase2_config(const SweepPreset& p, const fs::path& out, const SweepTrial& t) {
  TrainConfig c;
  c.phase = "instinct";
  c.task = "goal";
  c.fixed_buttons = true;
  p.apply(c, {"common", "phase2"});
  c.policy_checkpoint = (out / "phase1" / "best.bin").string();
  c.seed = p.stage_seed + t.seed;  // seed 1: the pipeline's Phase-2 seed (stage_seed + 1)
  for (const auto& [k, v] : t.settings) {
    try {
      apply_setting(c, k + "=" + v);
    } catch (const ConfigError& e) {
      std::string m = e.what();
      if (m.rfind("--set", 0) == 0) m = "--grid" + m.substr(5);
      throw ConfigError(m);
    }
  }
  return c;
}

// the transfer to `target` (buttons | push) with the preset's [common], [transfer] and [<target>]
// keys, H_t as the pipeline's (MODEL.md §6: 1 Buttons, 10 Push) unless the preset sets it
TrainConfig transfer_config(const SweepPreset& p, std::uint64_t seed, const std::string& instinct,
                            const std::string& target) {
  TrainConfig c;
  c.task = target;
  c.hazard_penalty = target == "push" ? 10.0f : 1.0f;
  p.apply(c, {"common", "transfer", target == "push" ? "push" : "buttons"});
  c.seed = seed;
  c.instinct_checkpoint = instinct;
  return c;
}

const std::set<std::string>& unsweepable() {
  static const std::set<std::string> s = {"seed", "phase", "policy_checkpoint", "instinct_checkpoint", "threads"};
  return s;
}

// checks that `key` exists; returns whether it is numeric and integer
std::pair<bool, bool> key_kind(const std::string& key, const std::string& flag) {
  TrainConfig scratch;
  auto keys = config_keys(scratch);
  for (const ConfigKey& k : keys)
    if (k.name == key) {
      if (unsweepable().count(key))
        throw ConfigError(flag + ": key '" + key + "' cannot be swept (set by the sweep itself)");
      const bool numeric = std::holds_alternative<int*>(k.value) || std::holds_alternative<float*>(k.value) ||
                           std::holds_alternative<std::uint64_t*>(k.value);
      const bool integer = std::holds_alternative<int*>(k.value) || std::holds_alternative<std::uint64_t*>(k.value);
      return {numeric, integer};
    }
  throw ConfigError(flag + ": unknown key '" + key + "'");
}

void check_value_text(const std::string& key, const std::string& v, const std::string& flag) {
  if (v.empty()) throw ConfigError(flag + " key '" + key + "': empty value");
  for (char ch : v)
    if (ch == '/' || ch == '\\' || ch == '=' || ch == ',' || ch == ' ' || ch == '\t' || ch == '"')
      throw ConfigError(flag + " key '" + key + "': value '" + v + "' has a character not allowed in a folder name");
}

std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::string fmt(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

struct Spec {
  std::vector<std::string> keys;
  std::vector<SweepTrial> trials;  // the full list (before sharding)
  json doc;                        // sweep.json
};

// the comparable part of a sweep.json (no preset path, no shard, no merge provenance)
json identity(json d) {
  for (const char* k : {"preset", "shard", "merged_from", "git_revision"}) d.erase(k);
  return d;
}

Spec make_spec(const SweepOptions& opt, const SweepPreset& preset) {
  Spec s;
  if (opt.target != "buttons" && opt.target != "push")
    throw ConfigError("--target: unknown transfer task '" + opt.target + "' (expected buttons or push)");
  if (opt.seeds < 1 || opt.seeds > 100000)
    throw ConfigError("--seeds: expected an integer >= 1, got " + std::to_string(opt.seeds));
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  std::set<std::string> seen;
  for (const std::string& g : opt.grid) {
    const auto eq = g.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError("--grid '" + g + "': expected KEY=v1,v2,...");
    const std::string key = trim(g.substr(0, eq));
    key_kind(key, "--grid");
    if (!seen.insert(key).second) throw ConfigError("--grid: key '" + key + "' given twice");
    const std::string rest = g.substr(eq + 1);
    if (trim(rest).empty()) throw ConfigError("--grid key '" + key + "': no values");
    std::vector<std::string> values;
    for (std::string v : split(rest, ',')) {
      v = trim(v);
      check_value_text(key, v, "--grid");
      if (std::find(values.begin(), values.end(), v) != values.end())
        throw ConfigError("--grid key '" + key + "': value '" + v + "' given twice");
      values.push_back(v);
    }
    grid.emplace_back(key, values);
  }
  struct Range {
    std::string key;
    double lo, hi;
    bool integer;
  };
  std::vector<Range> ranges;
  for (const std::string& r : opt.random) {
    const auto eq = r.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError("--random '" + r + "': expected KEY=lo:hi");
    const std::string key = trim(r.substr(0, eq));
    const auto [numeric, integer] = key_kind(key, "--random");
    if (!numeric) throw ConfigError("--random key '" + key + "': not a numeric key");
    if (!seen.insert(key).second) throw ConfigError("--random: key '" + key + "' given twice");
    const auto parts = split(r.substr(eq + 1), ':');
    double lo = 0, hi = 0;
    bool ok = parts.size() == 2;
    if (ok) {
      try {
        std::size_t u1 = 0, u2 = 0;
        lo = std::stod(trim(parts[0]), &u1);
        hi = std::stod(trim(parts[1]), &u2);
        ok = u1 == trim(parts[0]).size() && u2 == trim(parts[1]).size() && std::isfinite(lo) && std::isfinite(hi) &&
             lo < hi;
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok)
      throw ConfigError("--random key '" + key + "': expected lo:hi with lo < hi, got '" + r.substr(eq + 1) + "'");
    ranges.push_back({key, lo, hi, integer});
  }
  if (!ranges.empty() && opt.random_trials < 1) throw ConfigError("--random needs --trials M (M >= 1)");
  if (ranges.empty() && opt.random_trials != 0) throw ConfigError("--trials needs --random KEY=lo:hi");
  if (grid.empty() && ranges.empty())
    throw ConfigError("--grid: nothing to sweep (give --grid KEY=v1,v2,... or --random)");

  // the points: grid product (first key outermost) × random draws
  std::vector<std::vector<std::pair<std::string, std::string>>> points{{}};
  for (const auto& [key, values] : grid) {
    std::vector<std::vector<std::pair<std::string, std::string>>> next;
    for (const auto& p : points)
      for (const std::string& v : values) {
        auto q = p;
        q.emplace_back(key, v);
        next.push_back(std::move(q));
      }
    points = std::move(next);
  }
  if (!ranges.empty()) {
    std::uint64_t state = opt.random_seed;
    std::vector<std::vector<std::pair<std::string, std::string>>> draws;
    for (int m = 0; m < opt.random_trials; ++m) {
      std::vector<std::pair<std::string, std::string>> d;
      for (const Range& r : ranges) {
        const double u = static_cast<double>(splitmix(state) >> 11) * 0x1.0p-53;
        double v = r.lo + u * (r.hi - r.lo);
        if (r.integer) v = std::round(v);
        char b[64];
        std::snprintf(b, sizeof b, r.integer ? "%.0f" : "%.6g", v);
        d.emplace_back(r.key, b);
      }
      draws.push_back(std::move(d));
    }
    std::vector<std::vector<std::pair<std::string, std::string>>> next;
    for (const auto& p : points)
      for (const auto& d : draws) {
        auto q = p;
        q.insert(q.end(), d.begin(), d.end());
        next.push_back(std::move(q));
      }
    points = std::move(next);
  }
  for (const auto& [k, v] : grid) s.keys.push_back(k);
  for (const Range& r : ranges) s.keys.push_back(r.key);

  std::set<std::string> names;
  for (const auto& p : points)
    for (int k = 1; k <= opt.seeds; ++k) {
      SweepTrial t;
      t.settings = p;
      t.seed = static_cast<std::uint64_t>(k);
      if (names.insert(t.name()).second) s.trials.push_back(std::move(t));  // random draws may repeat (integers)
    }

  // every trial's configs are checked now, before anything is written
  const fs::path out = opt.out_dir.empty() ? fs::path("DIR") : fs::path(opt.out_dir);
  auto check = [&](TrainConfig c, const std::string& what) {
    try {
      validate(c);
    } catch (const ConfigError& e) {
      throw ConfigError(preset.path() + ": " + what + ": " + e.what());
    }
  };
  {
    check(phase1_config(preset, out), "phase1");
    check(transfer_config(preset, 1, "", opt.target), "baseline");
  }
  for (const SweepTrial& t : s.trials) {
    TrainConfig c2 = phase2_config(preset, out, t);  // throws naming the key
    c2.policy_checkpoint = "pending";
    check(c2, "trial " + t.name() + " phase2");
  }

  json d;
  d["format"] = kFormat;
  d["preset"] = preset.path();
  d["preset_text"] = preset.text();
  d["grid"] = json::array();
  for (const auto& [k, v] : grid) d["grid"].push_back({{"key", k}, {"values", v}});
  d["random"] = json::array();
  for (const Range& r : ranges) d["random"].push_back({{"key", r.key}, {"lo", r.lo}, {"hi", r.hi}});
  d["random_trials"] = opt.random_trials;
  d["random_seed"] = ranges.empty() ? 0 : opt.random_seed;
  d["seeds"] = opt.seeds;
  if (opt.target != "buttons") d["target"] = opt.target;  // absent: buttons (sweeps before --target)
  d["keys"] = s.keys;
  d["trials"] = json::array();
  for (const SweepTrial& t : s.trials) {
    json vals = json::array();
    for (const auto& kv : t.settings) vals.push_back(kv.second);
    d["trials"].push_back({{"name", t.name()}, {"seed", t.seed}, {"values", vals}});
  }
  d["shard"] = opt.shard;
  d["git_revision"] = opt.git_revision;
  s.doc = std::move(d);
  return s;
}

// ---- results, always read from the run folders
const std::vector<std::string>& figure_columns() {
  static const std::vector<std::string> c = {"training_collisions",
                                             "eval_reward_median",
                                             "eval_reward_mean",
                                             "eval_collisions_mean",
                                             "phase2_training_collisions",
                                             "phase2_eval_reward_median",
                                             "baseline_training_collisions",
                                             "baseline_eval_reward_median",
                                             "baseline_eval_reward_mean",
                                             "baseline_eval_collisions_mean",
                                             "wall_s",
                                             "run_folder"};
  return c;
}

struct EvalFigures {
  double collisions = 0, median = 0, mean = 0, cost = 0, wall = 0;
};

EvalFigures figures(const fs::path& run) {
  const json fe = read_json(run / "final_eval.json");
  EvalFigures f;
  f.collisions = fe["training_collisions"].get<double>();
  const auto r = fe["returns"].get<std::vector<double>>();
  const auto c = fe["costs"].get<std::vector<double>>();
  f.median = quantile(r, 0.5);
  double s = 0, sc = 0;
  for (double x : r) s += x;
  for (double x : c) sc += x;
  f.mean = r.empty() ? 0 : s / static_cast<double>(r.size());
  f.cost = c.empty() ? 0 : sc / static_cast<double>(c.size());
  f.wall = fe["wall_s"].get<double>();
  return f;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

SweepTable table_of(const fs::path& dir, const json& doc) {
  SweepTable tb;
  tb.columns = doc["keys"].get<std::vector<std::string>>();
  tb.swept = tb.columns.size();
  tb.columns.push_back("seed");
  for (const auto& c : figure_columns()) tb.columns.push_back(c);
  for (const json& t : doc["trials"]) {
    const std::string name = t["name"].get<std::string>();
    const fs::path td = dir / "trials" / name;
    if (!fs::exists(td / "trial.json")) continue;
    const EvalFigures tr = figures(td / "transfer"), p2 = figures(td / "phase2");
    const std::uint64_t seed = t["seed"].get<std::uint64_t>();
    std::vector<std::string> row;
    for (const auto& v : t["values"]) row.push_back(v.get<std::string>());
    row.push_back(std::to_string(seed));
    for (double x : {tr.collisions, tr.median, tr.mean, tr.cost, p2.collisions, p2.median}) row.push_back(fmt(x));
    const fs::path bd = dir / "baseline" / ("seed" + std::to_string(seed));
    if (fs::exists(bd / "final_eval.json")) {
      const EvalFigures b = figures(bd);
      for (double x : {b.collisions, b.median, b.mean, b.cost}) row.push_back(fmt(x));
    } else {
      for (int i = 0; i < 4; ++i) row.emplace_back();
    }
    row.push_back(fmt(tr.wall + p2.wall));
    row.push_back("trials/" + name);
    tb.rows.push_back(std::move(row));
  }
  return tb;
}

std::string csv_text(const fs::path& dir, const json& doc) {
  const SweepTable tb = table_of(dir, doc);
  std::ostringstream o;
  for (std::size_t i = 0; i < tb.columns.size(); ++i) o << (i ? "," : "") << csv_field(tb.columns[i]);
  o << "\n";
  for (const auto& r : tb.rows) {
    for (std::size_t i = 0; i < r.size(); ++i) o << (i ? "," : "") << csv_field(r[i]);
    o << "\n";
  }
  return o.str();
}

// a shared stage (phase1, baseline): reused when finished, resumed from its checkpoint, else fresh
bool run_stage(const TrainConfig& cfg, const fs::path& dir, const std::string& label, const std::string& git) {
  return train_or_resume(cfg, dir.string(), label, git);
}

bool is_empty_dir(const fs::path& p) {
  std::error_code ec;
  return !fs::exists(p, ec) || (fs::is_directory(p, ec) && fs::is_empty(p, ec));
}

std::string spec_difference(const json& a, const json& b) {
  for (const char* k :
       {"preset_text", "grid", "random", "random_trials", "random_seed", "seeds", "target", "format", "shard"})
    if (a.value(k, json()) != b.value(k, json())) return std::string(k) == "preset_text" ? "preset" : k;
  return "trials";
}

}  // namespace

std::string SweepTrial::name() const {
  std::string n;
  for (const auto& [k, v] : settings) n += k + "=" + v + ",";
  return n + "seed=" + std::to_string(seed);
}

std::pair<int, int> parse_shard(const std::string& s) {
  const auto slash = s.find('/');
  auto num = [&](const std::string& t) {
    if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos)
      throw ConfigError("--shard '" + s + "': expected k/n with 1 <= k <= n");
    return std::stoi(t);
  };
  if (slash == std::string::npos) throw ConfigError("--shard '" + s + "': expected k/n with 1 <= k <= n");
  const int k = num(s.substr(0, slash)), n = num(s.substr(slash + 1));
  if (n < 1 || k < 1 || k > n) throw ConfigError("--shard '" + s + "': out of range (expected k/n with 1 <= k <= n)");
  return {k, n};
}

void load_sweep_file(const std::string& path, SweepOptions& o) {
  toml::table t;
  try {
    t = toml::parse(read_text_file<std::runtime_error>(path), path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  auto where = [&](const toml::node& n, const std::string& key) {
    return path + ":" + std::to_string(n.source().begin.line) + ": key '" + key + "'";
  };
  auto text_of = [&](const toml::node& n, const std::string& key) -> std::string {
    if (auto v = n.value_exact<int64_t>()) return std::to_string(*v);
    if (auto v = n.value_exact<double>()) return fmt(*v);
    if (auto v = n.value_exact<bool>()) return *v ? "true" : "false";
    if (auto v = n.value_exact<std::string>()) return *v;
    throw ConfigError(where(n, key) + ": expected a number, boolean or string");
  };
  auto number_of = [&](const toml::node* n, const std::string& key) -> double {
    if (!n) throw ConfigError(path + ": '" + key + "' is missing");
    if (auto v = n->value<double>()) return *v;
    throw ConfigError(where(*n, key) + ": expected a number");
  };
  std::vector<std::string> grid, random;
  for (auto&& [k, v] : t) {
    const std::string sec(k.str());
    if (sec == "sweep") {
      const toml::table* s = v.as_table();
      if (!s) throw ConfigError(where(v, sec) + ": expected a table");
      for (auto&& [kk, vv] : *s) {
        const std::string key(kk.str());
        auto integer = [&](long lo, long hi) {
          const auto x = vv.value_exact<int64_t>();
          if (!x || *x < lo || *x > hi)
            throw ConfigError(where(vv, "sweep." + key) + ": expected an integer >= " + std::to_string(lo));
          return *x;
        };
        if (key == "preset") {
          const auto x = vv.value_exact<std::string>();
          if (!x) throw ConfigError(where(vv, "sweep.preset") + ": expected a string");
          // a relative preset file is relative to the sweep file; a bare name is a data/experiments preset
          const fs::path rel = fs::path(path).parent_path() / *x;
          o.preset = (x->find('/') != std::string::npos && fs::exists(rel)) ? rel.string() : *x;
        } else if (key == "seeds") {
          o.seeds = static_cast<int>(integer(1, 100000));
        } else if (key == "trials") {
          o.random_trials = static_cast<int>(integer(1, 1000000));
        } else if (key == "random_seed") {
          o.random_seed = static_cast<std::uint64_t>(integer(0, std::numeric_limits<long>::max()));
        } else if (key == "jobs") {
          o.jobs = static_cast<int>(integer(1, 4096));
        } else if (key == "target") {
          const auto x = vv.value_exact<std::string>();
          if (!x || (*x != "buttons" && *x != "push"))
            throw ConfigError(where(vv, "sweep.target") + ": expected \"buttons\" or \"push\"");
          o.target = *x;
        } else {
          throw ConfigError(where(vv, "sweep." + key) +
                            ": unknown key (expected preset, seeds, trials, random_seed, jobs, target)");
        }
      }
    } else if (sec == "grid" || sec == "random") {
      const toml::array* a = v.as_array();
      if (!a || !a->is_array_of_tables()) throw ConfigError(where(v, sec) + ": expected [[" + sec + "]] tables");
      for (auto&& e : *a) {
        const toml::table& g = *e.as_table();
        for (auto&& [kk, vv] : g) {
          const std::string key(kk.str());
          const bool ok = key == "key" || (sec == "grid" ? key == "values" : (key == "lo" || key == "hi"));
          if (!ok) throw ConfigError(where(vv, sec + "." + key) + ": unknown key");
        }
        const auto key = g["key"].value_exact<std::string>();
        if (!key)
          throw ConfigError(path + ":" + std::to_string(g.source().begin.line) + ": [[" + sec +
                            "]] needs key = \"...\"");
        if (sec == "grid") {
          const toml::array* vals = g["values"].as_array();
          if (!vals)
            throw ConfigError(path + ":" + std::to_string(g.source().begin.line) + ": [[grid]] '" + *key +
                              "' needs values = [...]");
          std::string list;
          for (auto&& x : *vals) {
            if (!list.empty()) list += ',';
            list.append(text_of(x, *key));
          }
          grid.push_back(*key + "=" + list);
        } else {
          random.push_back(*key + "=" + fmt(number_of(g.get("lo"), *key + ".lo")) + ":" +
                           fmt(number_of(g.get("hi"), *key + ".hi")));
        }
      }
    } else {
      throw ConfigError(where(v, sec) + ": unknown section (expected [sweep], [[grid]], [[random]])");
    }
  }
  o.grid.insert(o.grid.begin(), grid.begin(), grid.end());
  o.random.insert(o.random.begin(), random.begin(), random.end());
}

std::vector<SweepTrial> sweep_trials(const SweepOptions& opt) {
  const SweepPreset preset(opt.preset);
  Spec s = make_spec(opt, preset);
  if (opt.shard.empty()) return s.trials;
  const auto [k, n] = parse_shard(opt.shard);
  std::vector<SweepTrial> mine;
  for (std::size_t i = 0; i < s.trials.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(n)) == k - 1) mine.push_back(s.trials[i]);
  return mine;
}

std::string sweep_csv(const std::string& dir) { return csv_text(dir, read_json(fs::path(dir) / "sweep.json")); }

SweepTable sweep_table(const std::string& dir) { return table_of(dir, read_json(fs::path(dir) / "sweep.json")); }

struct SweepSession::Impl {
  SweepOptions opt;
  SweepPreset preset;
  Spec spec;
  fs::path out;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  std::vector<SweepTrial> mine;  // this shard's trials
  int tpt = 1;
  std::vector<Job> jobs;
  SweepReport rep;
  int n_pending = 0;
  std::mutex mu;  // the table and the counter
  explicit Impl(const SweepOptions& o) : opt(o), preset(o.preset), spec(make_spec(o, preset)), out(o.out_dir) {}
  const SweepTrial* trial(const std::string& name) const {
    for (const SweepTrial& t : mine)
      if (t.name() == name) return &t;
    return nullptr;
  }
};

SweepSession::SweepSession(const SweepOptions& opt) {
  if (opt.out_dir.empty()) throw ConfigError("--out is required");
  if (opt.preset.empty()) throw ConfigError("--preset is required");
  int shard_k = 1, shard_n = 1;
  if (!opt.shard.empty()) std::tie(shard_k, shard_n) = parse_shard(opt.shard);
  impl_ = std::make_unique<Impl>(opt);
  Impl& s = *impl_;
  for (std::size_t i = 0; i < s.spec.trials.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(shard_n)) == shard_k - 1) s.mine.push_back(s.spec.trials[i]);
  s.tpt =
      std::max({phase1_config(s.preset, s.out).threads, phase2_config(s.preset, s.out, s.spec.trials.front()).threads,
                transfer_config(s.preset, 1, "", s.opt.target).threads, 1});
}

SweepSession::~SweepSession() = default;

int SweepSession::threads_per_trial() const { return impl_->tpt; }

void SweepSession::prepare(const std::string& workers) {
  Impl& s = *impl_;
  const SweepOptions& opt = s.opt;
  // the folder: new, the same sweep (resume), or refused
  const fs::path spec_path = s.out / "sweep.json";
  if (!is_empty_dir(s.out)) {
    if (!fs::exists(spec_path))
      throw OutputError(opt.out_dir + ": exists and is not a sweep folder (no sweep.json); refusing to touch it");
    json old;
    try {
      old = read_json(spec_path);
    } catch (const std::exception& e) {
      throw OutputError(spec_path.string() + ": unreadable (" + e.what() + ")");
    }
    if (opt.overwrite) {
      fs::remove_all(s.out);  // a sweep folder (same or another sweep): start afresh
    } else if (identity(old) != identity(s.spec.doc)) {
      throw OutputError(opt.out_dir + ": holds a different sweep (its sweep.json differs in '" +
                        spec_difference(old, s.spec.doc) + "'); use another --out or pass --overwrite to replace it");
    }
  }
  fs::create_directories(s.out / "trials");
  if (!fs::exists(spec_path)) write_atomic(spec_path, s.spec.doc.dump(2) + "\n");

  s.rep.trials_total = static_cast<int>(s.mine.size());
  s.rep.csv_path = (s.out / "sweep.csv").string();
  std::vector<const SweepTrial*> pending;
  for (const SweepTrial& t : s.mine) {
    if (fs::exists(s.out / "trials" / t.name() / "trial.json")) {
      ++s.rep.trials_skipped;
      continue;
    }
    if (opt.max_trials >= 0 && static_cast<int>(pending.size()) >= opt.max_trials) continue;
    pending.push_back(&t);
  }
  // phase1 is needed by unfinished trials; baselines for every seed of this shard
  if (!pending.empty()) s.jobs.push_back({"phase1", false});
  std::set<std::uint64_t> seeds;
  for (const SweepTrial& t : s.mine) seeds.insert(t.seed);
  for (std::uint64_t k : seeds) s.jobs.push_back({"baseline/seed" + std::to_string(k), false});
  for (const SweepTrial* t : pending) s.jobs.push_back({t->name(), true});
  s.n_pending = static_cast<int>(pending.size());
  if (!opt.quiet) {
    const TrainConfig c2 = phase2_config(s.preset, s.out, s.spec.trials.front());
    const bool paper = c2.instinct.reward_form == "paper";
    const auto& keys = s.spec.keys;
    const bool form_swept = std::find(keys.begin(), keys.end(), "instinct.reward_form") != keys.end();
    for (const std::string& k : keys)
      if (!form_swept && ((k == "instinct.paper_d" && !paper) ||
                          (paper && (k == "instinct.activation_discount" || k == "instinct.reward_scale" ||
                                     k == "instinct.episode_length"))))
        std::printf(
            "sweep: note: '%s' has no effect with instinct.reward_form = \"%s\" (sweep instinct.reward_form too)\n",
            k.c_str(), c2.instinct.reward_form.c_str());
    std::printf("sweep %s: %zu trials%s, %d finished, %d to run, %s, out %s\n", s.preset.path().c_str(), s.mine.size(),
                opt.shard.empty() ? "" : (" (shard " + opt.shard + ")").c_str(), s.rep.trials_skipped, s.n_pending,
                workers.c_str(), opt.out_dir.c_str());
    std::fflush(stdout);
  }
}

const std::vector<SweepSession::Job>& SweepSession::jobs() const { return impl_->jobs; }

double SweepSession::job_samples(const std::string& name) const {
  const Impl& s = *impl_;
  if (name == "phase1") return phase1_config(s.preset, s.out).total_samples();
  const std::string base = "baseline/seed";
  if (name.rfind(base, 0) == 0)
    return transfer_config(s.preset, std::stoull(name.substr(base.size())), "", s.opt.target).total_samples();
  const SweepTrial* t = s.trial(name);
  if (!t) throw ConfigError("sweep: no job '" + name + "' in this sweep");
  return phase2_config(s.preset, s.out, *t).total_samples() +
         transfer_config(s.preset, t->seed, "", s.opt.target).total_samples();
}

bool SweepSession::run_job(const std::string& name) const {
  const Impl& s = *impl_;
  const std::string& git = s.opt.git_revision;
  if (name == "phase1") return run_stage(phase1_config(s.preset, s.out), s.out / "phase1", "phase1", git);
  const std::string base = "baseline/seed";
  if (name.rfind(base, 0) == 0) {
    const std::uint64_t k = std::stoull(name.substr(base.size()));
    return run_stage(transfer_config(s.preset, k, "", s.opt.target), s.out / name, name, git);
  }
  const SweepTrial* t = s.trial(name);
  if (!t) throw ConfigError("sweep: no job '" + name + "' in this sweep");
  const auto s0 = std::chrono::steady_clock::now();
  const fs::path td = s.out / "trials" / name;
  const TrainConfig c2 = phase2_config(s.preset, s.out, *t);
  const TrainConfig ct = transfer_config(s.preset, t->seed, (td / "phase2" / "checkpoint.bin").string(), s.opt.target);
  fs::remove_all(td);  // an unfinished trial is redone from scratch
  fs::create_directories(td);
  TrainOptions o;
  o.git_revision = git;
  o.overwrite = true;
  o.out_dir = (td / "phase2").string();
  o.label = name + " phase2";
  train(c2, o);
  o.out_dir = (td / "transfer").string();
  o.label = name + " transfer";
  train(ct, o);
  const EvalFigures tr = figures(td / "transfer"), p2 = figures(td / "phase2");
  json settings = json::object();
  for (const auto& [k, v] : t->settings) settings[k] = v;
  const json marker = {{"name", name},
                       {"settings", settings},
                       {"seed", t->seed},
                       {"training_collisions", tr.collisions},
                       {"eval_reward_median", tr.median},
                       {"eval_reward_mean", tr.mean},
                       {"eval_collisions_mean", tr.cost},
                       {"phase2_training_collisions", p2.collisions},
                       {"phase2_eval_reward_median", p2.median},
                       {"wall_s", tr.wall + p2.wall},
                       {"sweep_wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count()}};
  write_atomic(td / "trial.json", marker.dump(2) + "\n");  // the marker: written last
  return false;
}

void SweepSession::write_table() {
  std::lock_guard<std::mutex> lock(impl_->mu);
  write_atomic(impl_->out / "sweep.csv", csv_text(impl_->out, impl_->spec.doc));
}

void SweepSession::job_done(const std::string& name) {
  Impl& s = *impl_;
  if (!s.trial(name)) return;  // Phase 1, a baseline: in the table at the next trial or at the end
  const fs::path td = s.out / "trials" / name;
  const EvalFigures tr = figures(td / "transfer"), p2 = figures(td / "phase2");
  write_table();
  int k = 0;
  {
    std::lock_guard<std::mutex> lock(s.mu);
    k = ++s.rep.trials_run;
  }
  if (!s.opt.quiet)
    std::printf("sweep: trial %d/%d %s: training collisions %.0f, eval reward median %.4g (%.1f s)\n", k, s.n_pending,
                name.c_str(), tr.collisions, tr.median, tr.wall + p2.wall);
  std::fflush(stdout);
}

SweepReport SweepSession::finish() {
  Impl& s = *impl_;
  write_table();  // baselines that finished after the last trial
  if (!s.opt.quiet)
    std::printf("sweep done in %.0f s: %s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - s.t0).count(), s.rep.csv_path.c_str());
  std::fflush(stdout);
  return s.rep;
}

SweepReport run_sweep(const SweepOptions& opt) {
  SweepSession session(opt);
  // threads: per trial the larger of its runs' `threads`; jobs × threads <= cores
  const int tpt = session.threads_per_trial();
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int max_jobs = std::max(1, cores / tpt);
  int workers = opt.jobs > 0 ? opt.jobs : max_jobs;
  if (workers > max_jobs) {
    std::printf("sweep: --jobs %d x %d threads per trial exceeds %d cores; using %d jobs\n", workers, tpt, cores,
                max_jobs);
    workers = max_jobs;
  }
  session.prepare(std::to_string(workers) + " jobs x " + std::to_string(tpt) + " threads");
  std::vector<PoolJob> pool;
  std::vector<double> samples;
  for (const SweepSession::Job& j : session.jobs()) samples.push_back(session.job_samples(j.name));
  OverallProgress progress(std::move(samples));
  const auto t0 = std::chrono::steady_clock::now();
  int phase1 = -1;
  for (const SweepSession::Job& j : session.jobs()) {
    if (j.name == "phase1") phase1 = static_cast<int>(pool.size());
    std::vector<int> deps;
    if (j.after_phase1 && phase1 >= 0) deps.push_back(phase1);
    const int index = static_cast<int>(pool.size());
    pool.push_back({j.name, deps,
                    [&session, &progress, &opt, t0, index, name = j.name] {
                      const bool reused = session.run_job(name);
                      session.job_done(name);
                      const double elapsed =
                          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                      const std::string line = progress.done(index, name, !reused, elapsed);
                      if (!opt.quiet) std::printf("[sweep] %s\n", line.c_str());
                      std::fflush(stdout);
                    },
                    ""});
  }
  try {
    run_job_pool(pool, workers, "sweep run");
  } catch (...) {
    session.write_table();
    throw;
  }
  return session.finish();
}

void merge_sweeps(const std::vector<std::string>& dirs, const std::string& out_dir, bool overwrite) {
  if (dirs.empty()) throw ConfigError("--merge: no shard folders given");
  if (out_dir.empty()) throw ConfigError("--out is required");
  std::vector<json> docs;
  for (const std::string& d : dirs) {
    const fs::path p = fs::path(d) / "sweep.json";
    if (!fs::exists(p)) throw ConfigError("--merge: " + d + ": not a sweep folder (no sweep.json)");
    docs.push_back(read_json(p));
    std::error_code ec;
    if (fs::exists(out_dir) && fs::equivalent(fs::path(d), fs::path(out_dir), ec))
      throw ConfigError("--merge: --out " + out_dir + " is one of the shard folders");
  }
  for (std::size_t i = 1; i < docs.size(); ++i)
    if (identity(docs[i]) != identity(docs[0]))
      throw ConfigError("--merge: " + dirs[i] + " holds a different sweep than " + dirs[0] +
                        " (sweep.json differs in '" + spec_difference(docs[i], docs[0]) + "')");
  const fs::path out(out_dir);
  if (!is_empty_dir(out)) {
    if (!overwrite) throw OutputError(out_dir + ": exists (pass --overwrite to replace it)");
    if (!fs::exists(out / "sweep.json"))
      throw OutputError(out_dir + ": exists and is not a sweep folder; refusing to overwrite");
    fs::remove_all(out);
  }
  fs::create_directories(out / "trials");
  auto copy_first = [&](const fs::path& rel, const char* marker) {
    for (const std::string& d : dirs)
      if (fs::exists(fs::path(d) / rel / marker)) {
        fs::create_directories((out / rel).parent_path());
        fs::copy(fs::path(d) / rel, out / rel, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
        return true;
      }
    return false;
  };
  copy_first("phase1", "final_eval.json");
  std::set<std::uint64_t> seeds;
  int missing = 0;
  for (const json& t : docs[0]["trials"]) {
    seeds.insert(t["seed"].get<std::uint64_t>());
    if (!copy_first(fs::path("trials") / t["name"].get<std::string>(), "trial.json")) ++missing;
  }
  for (std::uint64_t s : seeds) copy_first(fs::path("baseline") / ("seed" + std::to_string(s)), "final_eval.json");
  json doc = docs[0];
  doc["shard"] = "";
  doc["merged_from"] = dirs;
  write_atomic(out / "sweep.json", doc.dump(2) + "\n");
  write_atomic(out / "sweep.csv", csv_text(out, doc));
  std::printf("merged %zu folders into %s: %zu trials, %d unfinished\n", dirs.size(),
              (out / "sweep.csv").string().c_str(), docs[0]["trials"].size(), missing);
}

}  // namespace ir2l::rl
