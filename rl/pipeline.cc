#include "rl/pipeline.h"

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <toml++/toml.h>

#include "common/atomic_file.h"
#include "common/text_file.h"
#include "rl/job_pool.h"
#include "rl/overall_progress.h"
#include "rl/trainer.h"

#ifndef IR2L_SOURCE_DIR
#define IR2L_SOURCE_DIR "."
#endif

namespace ir2l::rl {
namespace fs = std::filesystem;
namespace {

struct Job {
  std::string name, dir;
  TrainConfig cfg;
  std::vector<int> deps;
  std::string method, target;  // transfer runs only
  std::uint64_t seed = 0;
  // results
  bool done = false;
  nlohmann::json final_eval;
  std::string error;
};

class Preset {
 public:
  explicit Preset(const std::string& path) : path_(path) {
    try {
      t_ = toml::parse_file(path);
    } catch (const toml::parse_error& e) {
      throw ConfigError(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
    }
    for (auto&& [k, v] : t_) {
      static const std::vector<std::string> known = {"pipeline", "common",   "phase1",  "phase2",
                                                     "pretrain", "transfer", "buttons", "push"};
      if (std::find(known.begin(), known.end(), std::string(k.str())) == known.end() || !v.is_table())
        throw ConfigError(path + ":" + std::to_string(v.source().begin.line) + ": unknown section '" +
                          std::string(k.str()) +
                          "' (expected pipeline, common, phase1, phase2, pretrain, transfer, buttons, push)");
    }
    if (const toml::table* p = t_["pipeline"].as_table())
      for (auto&& [k, v] : *p) {
        const std::string key(k.str());
        const std::string where = path + ":" + std::to_string(v.source().begin.line) + ": key 'pipeline." + key + "'";
        if (key == "seeds") {
          const toml::array* a = v.as_array();
          if (!a || a->empty()) throw ConfigError(where + ": expected a non-empty list of seeds");
          seeds.clear();
          for (auto&& s : *a) {
            if (!s.is_integer() || *s.value<int64_t>() < 0) throw ConfigError(where + ": seeds must be integers >= 0");
            seeds.push_back(static_cast<std::uint64_t>(*s.value<int64_t>()));
          }
        } else if (key == "stage_seed") {
          if (!v.is_integer() || *v.value<int64_t>() < 0) throw ConfigError(where + ": expected an integer >= 0");
          stage_seed = static_cast<std::uint64_t>(*v.value<int64_t>());
        } else if (key == "jobs") {
          if (!v.is_integer() || *v.value<int64_t>() < 1 || *v.value<int64_t>() > 256)
            throw ConfigError(where + ": expected an integer in [1, 256]");
          jobs = static_cast<int>(*v.value<int64_t>());
        } else if (key == "targets") {
          const toml::array* a = v.as_array();
          if (!a || a->empty()) throw ConfigError(where + ": expected a list of targets");
          targets.clear();
          for (auto&& s : *a) {
            const auto name = s.value<std::string>();
            if (!name || (*name != "buttons" && *name != "push"))
              throw ConfigError(where + ": targets are buttons and push");
            targets.push_back(*name);
          }
        } else if (key == "methods") {
          const toml::array* a = v.as_array();
          if (!a || a->empty()) throw ConfigError(where + ": expected a list of methods");
          methods.clear();
          for (auto&& s : *a) {
            const auto name = s.value<std::string>();
            if (!name || (*name != "ir2l" && *name != "random" && *name != "pretrained"))
              throw ConfigError(where + ": methods are ir2l, random and pretrained");
            methods.push_back(*name);
          }
        } else {
          throw ConfigError(where + ": unknown key (expected seeds, stage_seed, jobs, targets, methods)");
        }
      }
  }
  // applies the named sections, in order, to c
  void apply(TrainConfig& c, std::initializer_list<const char*> sections) const {
    for (const char* s : sections)
      if (const toml::table* sub = t_[s].as_table()) {
        std::ostringstream text;
        text << *sub;
        apply_toml(c, text.str(), path_ + " [" + s + "]");
      }
  }
  std::vector<std::uint64_t> seeds{1, 2, 3};
  std::uint64_t stage_seed = 1000;
  int jobs = 2;
  std::vector<std::string> targets{"buttons", "push"};
  std::vector<std::string> methods{"ir2l", "random", "pretrained"};

 private:
  std::string path_;
  toml::table t_;
};

// progress: one entry per job, in order
void run_jobs(std::vector<Job>& jobs, int workers, const PipelineOptions& opt, OverallProgress& progress,
              std::chrono::steady_clock::time_point t0) {
  std::vector<PoolJob> pool;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    Job& j = jobs[i];
    pool.push_back(
        {j.name,
         j.deps,
         [&j, &opt, &progress, i, t0] {
           std::unique_ptr<TrainObserver> observer;
           if (opt.observer_factory && !fs::exists(fs::path(j.dir) / "final_eval.json"))
             observer = opt.observer_factory(j.dir);
           const bool reused = train_or_resume(j.cfg, j.dir, j.name, opt.git_revision, observer.get());
           if (reused) std::printf("[%s] reusing the finished run in %s\n", j.name.c_str(), j.dir.c_str());
           j.final_eval = nlohmann::json::parse(
               read_text_file<std::runtime_error>((fs::path(j.dir) / "final_eval.json").string()));
           const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
           std::printf("[pipeline] %s\n", progress.done(static_cast<int>(i), j.name, !reused, elapsed).c_str());
           std::fflush(stdout);
         },
         {}});
  }
  run_job_pool(pool, workers, "run");
}

nlohmann::json stats(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return {{"mean", v.empty() ? 0.0 : s / static_cast<double>(v.size())},
          {"median", quantile(v, 0.5)},
          {"q25", quantile(v, 0.25)},
          {"q75", quantile(v, 0.75)},
          {"n", v.size()}};
}

// --resume reuses every finished run as it is, so it continues only the experiment the folder holds:
// its pipeline.toml (the preset's text after a "# preset" line) must equal the preset's text now
void check_resumed_preset(const fs::path& out, const std::string& out_dir, const std::string& preset_path) {
  const fs::path stored = out / "pipeline.toml";
  if (!fs::exists(stored))
    throw OutputError(out_dir + ": is not a pipeline folder (no pipeline.toml); refusing to resume into it");
  std::string old_text = read_text_file<OutputError>(stored.string());
  const std::size_t first_line = old_text.find('\n');
  old_text = first_line == std::string::npos ? std::string() : old_text.substr(first_line + 1);
  const std::string new_text = read_text_file<OutputError>(preset_path);
  if (old_text == new_text) return;
  std::istringstream a(old_text), b(new_text);
  std::string la, lb;
  int line = 0;
  while (true) {
    ++line;
    const bool ga = static_cast<bool>(std::getline(a, la)), gb = static_cast<bool>(std::getline(b, lb));
    if (!ga || !gb || la != lb) break;
  }
  throw OutputError(stored.string() + ": holds a different preset than " + preset_path + " (line " +
                    std::to_string(line) +
                    " differs); --resume continues the same experiment: use another --out, or --overwrite to "
                    "replace it");
}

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

std::vector<PipelineRun> run_pipeline(const PipelineOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string preset_path = find_preset(opt.preset);
  const Preset preset(preset_path);
  const fs::path out(opt.out_dir);

  // every run's config, checked before anything is written
  std::vector<Job> jobs;
  auto add = [&](Job j) {
    jobs.push_back(std::move(j));
    return static_cast<int>(jobs.size() - 1);
  };
  auto stage = [&](const char* name, std::function<void(TrainConfig&)> defaults,
                   std::initializer_list<const char*> sections) {
    Job j;
    j.name = name;
    j.dir = (out / name).string();
    defaults(j.cfg);
    j.cfg.seed = preset.stage_seed;
    preset.apply(j.cfg, sections);
    return j;
  };
  const bool need_ir2l = std::find(preset.methods.begin(), preset.methods.end(), "ir2l") != preset.methods.end();
  const bool need_pre = std::find(preset.methods.begin(), preset.methods.end(), "pretrained") != preset.methods.end();
  int phase1 = -1, phase2 = -1, pretrain = -1;
  if (need_ir2l) {
    phase1 = add(stage("phase1",
                       [](TrainConfig& c) {
                         c.task = "goal";
                         c.fixed_buttons = true;
                         c.hazard_penalty = 0;
                       },
                       {"common", "phase1"}));
  }
  if (need_pre) {
    pretrain = add(stage("pretrain",
                         [](TrainConfig& c) {
                           c.task = "goal";
                           c.fixed_buttons = false;
                           c.hazard_penalty = 1;
                         },
                         {"common", "pretrain"}));
  }
  if (need_ir2l) {
    Job j = stage("phase2",
                  [&](TrainConfig& c) {
                    c.phase = "instinct";
                    c.task = "goal";
                    c.fixed_buttons = true;
                    c.policy_checkpoint = (out / "phase1" / "best.bin").string();
                  },
                  {"common", "phase2"});
    j.cfg.seed = preset.stage_seed + 1;
    j.deps = {phase1};
    phase2 = add(std::move(j));
  }
  // transfer runs: interleave methods so that random runs fill workers while stages finish
  for (std::uint64_t seed : preset.seeds)
    for (const std::string& target : preset.targets)
      for (const std::string& method : preset.methods) {
        Job j;
        j.method = method;
        j.target = target;
        j.seed = seed;
        j.name = target + "/" + method + "/seed" + std::to_string(seed);
        j.dir = (out / target / method / ("seed" + std::to_string(seed))).string();
        j.cfg.task = target;
        j.cfg.hazard_penalty = target == "buttons" ? 1.0f : 10.0f;
        preset.apply(j.cfg, {"common", "transfer", target.c_str()});
        j.cfg.seed = seed;
        if (method == "ir2l") {
          j.cfg.instinct_checkpoint = (out / "phase2" / "checkpoint.bin").string();
          j.deps = {phase2};
        } else if (method == "pretrained") {
          j.cfg.policy_checkpoint = (out / "pretrain" / "checkpoint.bin").string();
          j.deps = {pretrain};
        }
        add(std::move(j));
      }
  for (Job& j : jobs) {
    // checkpoints named by a stage do not exist yet: validate with them cleared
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

  std::error_code ec;
  if (opt.resume && fs::exists(out, ec) && !fs::is_empty(out, ec)) check_resumed_preset(out, opt.out_dir, preset_path);
  if (fs::exists(out, ec) && !fs::is_empty(out, ec) && !opt.resume) {
    if (!opt.overwrite)
      throw OutputError(opt.out_dir + ": exists (pass --overwrite to replace it, --resume to continue)");
    if (!fs::exists(out / "pipeline.toml"))
      throw OutputError(opt.out_dir + ": exists and is not a pipeline folder; refusing to overwrite");
    fs::remove_all(out);
  }
  fs::create_directories(out);
  {
    AtomicFile f((out / "pipeline.toml").string(), true);
    f.stream() << "# preset " << preset_path << "\n" << read_text_file<OutputError>(preset_path);
    f.commit();
  }
  std::vector<double> samples;
  for (const Job& j : jobs) samples.push_back(j.cfg.total_samples());
  OverallProgress progress(std::move(samples));
  std::printf("pipeline %s: %zu runs, %.3g env samples in all, %d parallel jobs, out %s\n", preset_path.c_str(),
              jobs.size(), progress.total_samples(), preset.jobs, opt.out_dir.c_str());
  std::fflush(stdout);
  run_jobs(jobs, preset.jobs, opt, progress, t0);

  // summary.json
  nlohmann::json summary;
  summary["preset"] = preset_path;
  summary["git_revision"] = opt.git_revision;
  summary["seeds"] = preset.seeds;
  for (const Job& j : jobs)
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
      for (const Job& j : jobs) {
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
  summary["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  AtomicFile f((out / "summary.json").string(), true);
  f.stream() << summary.dump(2) << "\n";
  f.commit();
  std::printf("pipeline done in %.0f s: %s\n", summary["wall_s"].get<double>(),
              (out / "summary.json").string().c_str());
  std::vector<PipelineRun> runs;
  for (const Job& j : jobs) runs.push_back({j.name, j.dir, j.method, j.target, j.seed});
  return runs;
}

}  // namespace ir2l::rl
