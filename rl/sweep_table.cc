// sweep.csv and sweep_table(): one row per finished trial, always from the run folders
// (rl/sweep_internal.h).
#include <sstream>

#include "rl/evaluate.h"
#include "rl/sweep_internal.h"

namespace ir2l::rl {
namespace sweep_detail {
namespace {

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

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

}  // namespace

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

}  // namespace sweep_detail

using namespace sweep_detail;

std::string sweep_csv(const std::string& dir) { return csv_text(dir, read_json(fs::path(dir) / "sweep.json")); }

SweepTable sweep_table(const std::string& dir) { return table_of(dir, read_json(fs::path(dir) / "sweep.json")); }

}  // namespace ir2l::rl
