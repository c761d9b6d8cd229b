// summary.json once every run is finished: per target and method the training collisions, the final
// evaluation and the wall time; per target and baseline the statistics over seeds
// (rl/pipeline_internal.h).
#include "common/atomic_file.h"
#include "common/text_file.h"
#include "rl/pipeline_internal.h"
#include "rl/stats.h"

namespace ir2l::rl::pipeline_detail {
namespace {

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

}  // namespace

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

}  // namespace ir2l::rl::pipeline_detail
