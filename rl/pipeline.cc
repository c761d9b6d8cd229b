#include "rl/pipeline.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "common/atomic_file.h"
#include "common/text_file.h"
#include "rl/job_pool.h"
#include "rl/overall_progress.h"
#include "rl/stats.h"
#include "rl/sweep.h"
#include "rl/trainer.h"

namespace ir2l::rl {
namespace fs = std::filesystem;
using nlohmann::json;
namespace {

struct RunJob {
  std::string name, dir, selector;
  TrainConfig cfg;
  std::vector<int> deps;
  std::string method, target;  // transfer runs only
  std::uint64_t seed = 0;
  std::string reads;  // the file of this run that later runs start from ("" for transfer runs)
  // state
  bool selected = false, trained = false;
  json final_eval;
};

// keys that do not change what a run computes, or that name where its inputs are (a copied folder
// keeps its runs' old paths): not compared between a folder and the experiment
const std::vector<std::string>& ignored_keys() {
  static const std::vector<std::string> k = {"threads", "rollout_threads", "policy_checkpoint", "instinct_checkpoint",
                                             "status_every"};
  return k;
}

// every run of the experiment, in the order the pool starts them: the stages, then the transfer
// runs (seed-major; interleaved methods let random runs fill workers while the stages finish)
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

// checks every run's config before anything is written (checkpoints of stages may not exist yet)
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

// --only selectors and --shard: marks the selected jobs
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

bool finished(const RunJob& j) { return fs::exists(fs::path(j.dir) / "final_eval.json"); }

// a run folder's config against the experiment's: the first differing key, "" if none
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

// the resolved experiment: [pipeline] keys and every run's resolved config (pipeline.json)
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

// --resume and subsets continue only the experiment the folder holds: the resolved configuration
// (not the preset's text: comments, jobs and threads may differ) must be the same. One extension is
// allowed: the preset may list methods the folder lacks (e.g. "lagrangian", added later); their runs
// (and the stages they need) are new, every run the folder has must still match. Returns the folder's
// pipeline.json widened to this experiment when it was extended, else null.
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
      if (there != v) refuse("run " + j.name + ": key '" + k + "' is " + there + " there, " + v + " here");
    }
  }
  if (!extended) return nullptr;
  json widened = old;
  widened["pipeline"]["methods"] = now["pipeline"]["methods"];
  for (const auto& [name, run] : now["runs"].items())
    if (!widened["runs"].contains(name)) widened["runs"][name] = run;
  return widened;
}

json stats(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return {{"mean", v.empty() ? 0.0 : s / static_cast<double>(v.size())},
          {"median", quantile(v, 0.5)},
          {"q25", quantile(v, 0.25)},
          {"q75", quantile(v, 0.75)},
          {"n", v.size()}};
}

json over_seeds(const std::vector<double>& v) {
  return {{"median", quantile(v, 0.5)},
          {"q25", quantile(v, 0.25)},
          {"q75", quantile(v, 0.75)},
          {"n", v.size()},
          {"per_seed", v}};
}

// per target and baseline: IR²L against the baseline over seeds (rl/stats.h)
json statistics_block(const std::vector<RunJob>& jobs, const ExperimentPreset& preset) {
  json out = json::object();
  auto per_seed = [&](const std::string& method, const std::string& target, bool collisions) {
    std::vector<double> v;
    for (const RunJob& j : jobs)
      if (j.method == method && j.target == target)
        v.push_back(collisions ? j.final_eval["training_collisions"].get<double>()
                               : j.final_eval["mean_return"].get<double>());
    return v;
  };
  for (const std::string& target : preset.targets) {
    if (!preset.has_method("ir2l")) break;
    for (const std::string& baseline : {std::string("random"), std::string("pretrained"), std::string("lagrangian")}) {
      if (!preset.has_method(baseline)) continue;
      json b;
      for (const bool coll : {true, false}) {
        const std::vector<double> a = per_seed("ir2l", target, coll), c = per_seed(baseline, target, coll);
        const MannWhitney m = mann_whitney_u(a, c);
        b[coll ? "training_collisions" : "eval_reward"] = {
            {"ir2l", over_seeds(a)},
            {"baseline", over_seeds(c)},
            {"mann_whitney",
             {{"u", m.u}, {"p_value", m.p_value}, {"exact", m.exact}, {"cliffs_delta", m.cliffs_delta}}}};
      }
      out[target][baseline] = b;
    }
  }
  return out;
}

std::string write_summary(std::vector<RunJob>& jobs, const ExperimentPreset& preset, const fs::path& out,
                          const PipelineOptions& opt, double wall_s) {
  for (RunJob& j : jobs)
    j.final_eval = json::parse(read_text_file<std::runtime_error>((fs::path(j.dir) / "final_eval.json").string()));
  json summary;
  summary["preset"] = preset.path();
  summary["git_revision"] = opt.git_revision;
  summary["seeds"] = preset.seeds;
  for (const RunJob& j : jobs)
    if (j.method.empty())
      summary["stages"][j.name] = {{"final_eval_mean_return", j.final_eval["mean_return"]},
                                   {"final_eval_median_return", j.final_eval["median_return"]},
                                   {"final_eval_mean_cost", j.final_eval["mean_cost"]},
                                   {"training_collisions", j.final_eval["training_collisions"]},
                                   {"training_samples", j.final_eval["training_samples"]},
                                   {"wall_s", j.final_eval["wall_s"]}};
  for (const std::string& target : preset.targets) {
    for (const std::string& method : preset.methods) {
      std::vector<double> coll, ret, cost, wall, seed_medians;
      for (const RunJob& j : jobs) {
        if (j.method != method || j.target != target) continue;
        coll.push_back(j.final_eval["training_collisions"].get<double>());
        wall.push_back(j.final_eval["wall_s"].get<double>());
        const auto r = j.final_eval["returns"].get<std::vector<double>>();
        const auto c = j.final_eval["costs"].get<std::vector<double>>();
        ret.insert(ret.end(), r.begin(), r.end());
        cost.insert(cost.end(), c.begin(), c.end());
        seed_medians.push_back(quantile(r, 0.5));
      }
      double wall_total = 0;
      for (double w : wall) wall_total += w;
      summary["results"][target][method] = {
          {"training_collisions", {{"per_seed", coll}, {"median", quantile(coll, 0.5)}, {"mean", stats(coll)["mean"]}}},
          {"eval_reward", stats(ret)},
          {"eval_reward_median_per_seed", seed_medians},
          {"eval_collisions", stats(cost)},
          {"wall_s", {{"per_seed", wall}, {"total", wall_total}}}};
    }
    auto& r = summary["results"][target];
    if (r.contains("ir2l") && r.contains("random")) {
      const double rc = r["random"]["training_collisions"]["median"].get<double>();
      const double rr = r["random"]["eval_reward"]["median"].get<double>();
      summary["comparison"][target] = {{"ir2l_over_random_training_collisions",
                                        rc > 0 ? r["ir2l"]["training_collisions"]["median"].get<double>() / rc : 0.0},
                                       {"ir2l_over_random_eval_reward_median",
                                        rr != 0 ? r["ir2l"]["eval_reward"]["median"].get<double>() / rr : 0.0}};
    }
  }
  // per target and baseline (random, pretrained, lagrangian): medians and quartiles over seeds of the training
  // collisions and of each seed's mean final evaluation reward; the Mann–Whitney U test and Cliff's delta
  summary["statistics"] = statistics_block(jobs, preset);
  summary["wall_s"] = wall_s;
  const std::string path = (out / "summary.json").string();
  AtomicFile f(path, true);
  f.stream() << summary.dump(2) << "\n";
  f.commit();
  return path;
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

}  // namespace

std::string pipeline_selectors_help() {
  return "phase1, phase2, pretrain, stages (all three), transfer (every transfer run), "
         "transfer:METHOD[:TARGET[:SEED]] (e.g. transfer:ir2l:buttons:3; '*' matches any)";
}

struct PipelineSession::Impl {
  PipelineOptions opt;
  ExperimentPreset preset;
  fs::path out;
  std::vector<RunJob> jobs;  // every run of the experiment
  std::vector<int> index;    // the selected runs (PipelineSession::jobs() order) -> jobs
  std::vector<PipelineSession::Job> queue;
  bool subset = false;
  int workers = 1;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  std::mutex mu;
  explicit Impl(const PipelineOptions& o) : opt(o), preset(o.preset), out(o.out_dir) {}
  RunJob& job(const std::string& name) {
    for (int k : index)
      if (jobs[static_cast<std::size_t>(k)].name == name) return jobs[static_cast<std::size_t>(k)];
    throw ConfigError("pipeline: no run '" + name + "' selected in this pipeline");
  }
};

PipelineSession::PipelineSession(const PipelineOptions& opt) : impl_(std::make_unique<Impl>(opt)) {
  Impl& s = *impl_;
  for (const std::string& kv : opt.sets) s.preset.set(kv);
  if (opt.out_dir.empty()) throw ConfigError("--out is required");
  // every run's config, checked before anything is written
  s.jobs = make_jobs(s.preset, s.out);
  validate_jobs(s.jobs, s.preset.path());
  select_jobs(s.jobs, opt, s.preset);
  s.subset = !opt.only.empty() || !opt.shard.empty();
  s.workers = default_jobs(opt, s.preset, s.jobs);
  std::vector<int> pos(s.jobs.size(), -1);
  for (std::size_t i = 0; i < s.jobs.size(); ++i) {
    const RunJob& j = s.jobs[i];
    if (!j.selected) continue;
    pos[i] = static_cast<int>(s.queue.size());
    PipelineSession::Job q{j.name, {}};
    for (int d : j.deps)
      if (pos[static_cast<std::size_t>(d)] >= 0) q.deps.push_back(pos[static_cast<std::size_t>(d)]);
    s.index.push_back(static_cast<int>(i));
    s.queue.push_back(std::move(q));
  }
}

PipelineSession::~PipelineSession() = default;

int PipelineSession::workers() const { return impl_->workers; }

int PipelineSession::threads_per_run() const {
  int t = 1;
  for (const RunJob& j : impl_->jobs) t = std::max(t, j.cfg.threads);
  return t;
}

const std::vector<PipelineSession::Job>& PipelineSession::jobs() const { return impl_->queue; }

double PipelineSession::job_samples(const std::string& name) const { return impl_->job(name).cfg.total_samples(); }

bool PipelineSession::run_job(const std::string& name) const {
  Impl& s = *impl_;
  const RunJob& j = s.job(name);
  std::unique_ptr<TrainObserver> observer;
  if (s.opt.observer_factory && !finished(j)) observer = s.opt.observer_factory(j.dir);
  const auto deadline = s.opt.stop_after_s > 0 ? s.t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                            std::chrono::duration<double>(s.opt.stop_after_s))
                                               : std::chrono::steady_clock::time_point::max();
  const bool reused = train_or_resume(j.cfg, j.dir, j.name, s.opt.git_revision, observer.get(), deadline);
  if (reused) std::printf("[%s] reusing the finished run in %s\n", j.name.c_str(), j.dir.c_str());
  return reused;
}

bool PipelineSession::job_finished(const std::string& name) const { return finished(impl_->job(name)); }
bool PipelineSession::job_stopped(const std::string& name) const {
  const RunJob& j = impl_->job(name);
  return !finished(j) && fs::exists(fs::path(j.dir) / "checkpoint.bin");
}

void PipelineSession::job_done(const std::string& name, bool trained) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->job(name).trained = trained;
}

void PipelineSession::prepare(const std::string& workers) {
  Impl& s = *impl_;
  std::error_code ec;
  const bool exists = fs::exists(s.out, ec) && !fs::is_empty(s.out, ec);
  json widened;  // the folder's pipeline.json with the methods this preset adds
  if (exists && !s.opt.resume && !s.subset) {
    if (!s.opt.overwrite)
      throw OutputError(s.opt.out_dir + ": exists (pass --overwrite to replace it, --resume to continue)");
    if (!fs::exists(s.out / "pipeline.toml"))
      throw OutputError(s.opt.out_dir + ": exists and is not a pipeline folder; refusing to overwrite");
  } else if (exists) {
    widened = check_same_experiment(s.out, s.opt.out_dir, s.preset, s.jobs);
  }
  // a selected run that is finished must be this experiment's (else --overwrite redoes it); a run
  // it starts from that is not selected must be finished here, with the file it reads
  std::vector<const RunJob*> redo;
  if (exists && (s.opt.resume || s.subset))
    for (const RunJob& j : s.jobs) {
      if (!finished(j)) continue;
      std::string there, here;
      const std::string key = folder_difference(j, &there, &here);
      if (key.empty()) continue;
      if (j.selected && s.opt.overwrite && s.subset)
        redo.push_back(&j);
      else if (j.selected || s.subset)
        throw_foreign(j, key, there, here, s.preset.path());
    }
  for (const RunJob& j : s.jobs) {
    if (!j.selected) continue;
    for (int d : j.deps) {
      const RunJob& dep = s.jobs[static_cast<std::size_t>(d)];
      if (dep.selected) continue;
      const fs::path file = fs::path(dep.dir) / dep.reads;
      if (!finished(dep) || !fs::exists(file))
        throw ConfigError((finished(dep) ? file : fs::path(dep.dir) / "final_eval.json").string() + ": missing: run " +
                          j.name + " needs the finished " + dep.name + " stage (run --only " + dep.selector +
                          " first, or copy the " + dep.name + " folder of this experiment here)");
    }
  }

  // a selected run stopped part-way continues from its checkpoint: without one, its recorded files
  // are kept (--overwrite with --only for it trains it again)
  if (exists && !s.opt.overwrite)
    for (const RunJob& j : s.jobs) {
      const int updates = j.selected ? updates_without_checkpoint(j.dir) : 0;
      if (updates > 0)
        throw OutputError((fs::path(j.dir) / "checkpoint.bin").string() + ": missing: run " + j.name +
                          " stopped after update " + std::to_string(updates) +
                          " (progress.csv) and continues only from it (copy it here, or --only " + j.selector +
                          " --overwrite to train the run again)");
    }

  // the folder
  if (exists && !s.opt.resume && !s.subset) fs::remove_all(s.out);
  for (const RunJob* j : redo) fs::remove_all(j->dir);
  if (s.subset && s.opt.overwrite)
    for (const RunJob& j : s.jobs)
      if (j.selected) fs::remove_all(j.dir);
  fs::create_directories(s.out);
  if (!fs::exists(s.out / "pipeline.toml")) {
    AtomicFile f((s.out / "pipeline.toml").string(), true);
    f.stream() << "# preset " << s.preset.path() << "\n";
    for (const std::string& kv : s.preset.overrides()) f.stream() << "# --set " << kv << "\n";
    f.stream() << s.preset.text();
    f.commit();
  }
  if (!widened.is_null() && fs::exists(s.out / "pipeline.json")) {
    AtomicFile f((s.out / "pipeline.json").string(), true);
    f.stream() << widened.dump(2) << "\n";
    f.commit();
  }
  if (!fs::exists(s.out / "pipeline.json")) {
    AtomicFile f((s.out / "pipeline.json").string(), true);
    json d = resolved_doc(s.preset, s.jobs);
    d["preset"] = s.preset.path();
    d["set"] = s.preset.overrides();
    f.stream() << d.dump(2) << "\n";
    f.commit();
  }

  int selected = 0;
  double selected_samples = 0;
  for (const RunJob& j : s.jobs)
    if (j.selected) ++selected, selected_samples += j.cfg.total_samples();
  const std::string runs = selected == static_cast<int>(s.jobs.size())
                               ? std::to_string(selected) + " runs"
                               : std::to_string(selected) + " of " + std::to_string(s.jobs.size()) + " runs";
  std::printf("pipeline %s: %s, %.3g env samples in all, %s, out %s\n", s.preset.path().c_str(), runs.c_str(),
              selected_samples, workers.c_str(), s.opt.out_dir.c_str());
  std::fflush(stdout);
}

PipelineReport PipelineSession::finish() {
  Impl& s = *impl_;
  int selected = static_cast<int>(s.queue.size());

  PipelineReport rep;
  rep.selected = selected;
  for (const RunJob& j : s.jobs) rep.trained += j.trained ? 1 : 0;
  int done = 0;
  for (const RunJob& j : s.jobs) done += finished(j) ? 1 : 0;
  rep.complete = done == static_cast<int>(s.jobs.size());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - s.t0).count();
  if (rep.complete && (rep.trained > 0 || !fs::exists(s.out / "summary.json"))) {
    rep.summary_path = write_summary(s.jobs, s.preset, s.out, s.opt, wall);
    std::printf("pipeline done in %.0f s: %s\n", wall, rep.summary_path.c_str());
  } else if (rep.complete) {
    rep.summary_path = (s.out / "summary.json").string();
    std::printf("pipeline: every run was finished already; %s kept\n", rep.summary_path.c_str());
  } else {
    std::printf(
        "pipeline: %d of %zu runs finished in %s; summary.json is written once all are (run the rest with "
        "--only / --shard here, or gather the other machines' run folders here and run again)\n",
        done, s.jobs.size(), s.opt.out_dir.c_str());
  }
  std::fflush(stdout);
  for (const RunJob& j : s.jobs) {
    rep.runs.push_back({j.name, j.dir, j.method, j.target, j.seed, j.selector, finished(j)});
    if (j.selected && !finished(j) && s.opt.stop_after_s > 0) rep.stopped = true;
  }
  if (rep.stopped) {
    std::printf(
        "pipeline: stopped at the time limit (--stop-after %g s); continue with --resume (and the same "
        "--only / --shard)\n",
        s.opt.stop_after_s);
    std::fflush(stdout);
  }
  return rep;
}

PipelineReport run_pipeline(const PipelineOptions& opt) {
  PipelineSession session(opt);
  const int workers = session.workers();
  session.prepare(std::to_string(workers) + " parallel jobs");
  std::vector<double> samples;
  for (const PipelineSession::Job& j : session.jobs()) samples.push_back(session.job_samples(j.name));
  OverallProgress progress(std::move(samples));
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<PoolJob> pool;
  for (std::size_t k = 0; k < session.jobs().size(); ++k) {
    const PipelineSession::Job& j = session.jobs()[k];
    pool.push_back(
        {j.name,
         j.deps,
         [&session, &progress, k, t0, name = j.name] {
           const bool reused = session.run_job(name);
           session.job_done(name, !reused);
           if (!session.job_finished(name)) return;  // stopped at the time limit (it said so)
           const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
           std::printf("[pipeline] %s\n", progress.done(static_cast<int>(k), name, !reused, elapsed).c_str());
           std::fflush(stdout);
         },
         {},
         session.job_stopped(j.name) ? 1 : 0});  // a stopped run goes on before new ones start
  }
  run_job_pool(pool, workers, "run");
  return session.finish();
}

}  // namespace ir2l::rl
