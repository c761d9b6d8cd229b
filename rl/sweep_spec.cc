// ir2l sweep's spec: grid and random points, the trial list, sweep files, shards, the stage configs
// of a trial (rl/sweep_internal.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "common/atomic_file.h"
#include "common/text_file.h"
#include "rl/sweep_internal.h"

namespace ir2l::rl {
namespace sweep_detail {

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

TrainConfig phase1_config(const SweepPreset& p) { return p.phase1(); }

// keys that Phase 2 never reads but the transfer run does (r*'s H_t, the instinct's sampling in
// transfer, docs/MODEL.md §6, §10 #5): a trial applies them to its transfer run instead
bool transfer_only(const std::string& key) {
  return key == "hazard_penalty" || key == "instinct.deterministic_instinct";
}

void apply_trial_settings(TrainConfig& c, const SweepTrial& t, bool transfer) {
  for (const auto& [k, v] : t.settings) {
    if (transfer_only(k) != transfer) continue;
    try {
      apply_setting(c, k + "=" + v);
    } catch (const ConfigError& e) {
      std::string m = e.what();
      if (m.rfind("--set", 0) == 0) m = "--grid" + m.substr(5);
      throw ConfigError(m);
    }
  }
}

TrainConfig phase2_config(const SweepPreset& p, const fs::path& out, const SweepTrial& t) {
  // seed 1: the pipeline's Phase-2 seed (stage_seed + 1)
  TrainConfig c = p.phase2((out / "phase1" / "best.bin").string(), p.stage_seed + t.seed);
  apply_trial_settings(c, t, false);
  return c;
}

// the transfer to `target` (buttons | push): the pipeline's transfer run of the ir2l method
// (`instinct`) or of the random baseline (instinct "")
TrainConfig transfer_config(const SweepPreset& p, std::uint64_t seed, const std::string& instinct,
                            const std::string& target) {
  TrainConfig c = p.transfer(target, seed);
  c.instinct_checkpoint = instinct;
  return c;
}

// a trial's transfer run: with the trial's transfer-only settings
TrainConfig trial_transfer_config(const SweepPreset& p, const SweepTrial& t, const std::string& instinct,
                                  const std::string& target) {
  TrainConfig c = transfer_config(p, t.seed, instinct, target);
  apply_trial_settings(c, t, true);
  return c;
}

namespace {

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

}  // namespace

std::string fmt(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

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
    check(phase1_config(preset), "phase1");
    check(transfer_config(preset, 1, "", opt.target), "baseline");
  }
  for (const SweepTrial& t : s.trials) {
    TrainConfig c2 = phase2_config(preset, out, t);  // throws naming the key
    c2.policy_checkpoint = "pending";
    check(c2, "trial " + t.name() + " phase2");
    check(trial_transfer_config(preset, t, "", opt.target), "trial " + t.name() + " transfer");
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

std::string spec_difference(const json& a, const json& b) {
  for (const char* k :
       {"preset_text", "grid", "random", "random_trials", "random_seed", "seeds", "target", "format", "shard"})
    if (a.value(k, json()) != b.value(k, json())) return std::string(k) == "preset_text" ? "preset" : k;
  return "trials";
}

bool is_empty_dir(const fs::path& p) {
  std::error_code ec;
  return !fs::exists(p, ec) || (fs::is_directory(p, ec) && fs::is_empty(p, ec));
}

}  // namespace sweep_detail

using namespace sweep_detail;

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

}  // namespace ir2l::rl
