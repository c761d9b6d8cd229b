#include "rl/progress_log.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "common/atomic_file.h"

namespace ir2l::rl {

const std::vector<std::string>& progress_columns(bool lagrangian) {
  static const std::vector<std::string> cols = {"Train/Epoch",
                                                "Metrics/EpRet",
                                                "Metrics/EpCost",
                                                "Metrics/EpLen",
                                                "Metrics/EvalRet",
                                                "Metrics/EvalCost",
                                                "Metrics/EvalGoals",
                                                "Metrics/TrainCollisions",
                                                "Metrics/CumCollisions",
                                                "Metrics/TrainGoals",
                                                "Metrics/TrainReward",
                                                "Metrics/Modulation",
                                                "Loss/Loss_pi",
                                                "Loss/Loss_v",
                                                "Loss/Loss_total",
                                                "Train/Entropy",
                                                "Train/KL",
                                                "Train/ClipFraction",
                                                "Train/GradNorm",
                                                "Train/Std",
                                                "Train/LR",
                                                "Value/Return",
                                                "Value/Value",
                                                "Value/Adv",
                                                "Time/Rollout",
                                                "Time/Update",
                                                "Time/Eval",
                                                "Time/Total",
                                                "Time/FPS",
                                                "TotalEnvSteps"};
  static const std::vector<std::string> lag_cols = [] {
    std::vector<std::string> c = cols;
    for (const char* n : {"Lagrangian/Lambda", "Lagrangian/EpCost", "Loss/Loss_vc", "Value/CostValue"}) c.push_back(n);
    return c;
  }();
  return lagrangian ? lag_cols : cols;
}

std::vector<std::string> read_progress_header(const std::string& path, bool lagrangian) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line) || line.empty()) throw OutputError(path + ": no header line");
  const std::vector<std::string>& known = progress_columns(lagrangian);
  std::vector<std::string> cols;
  std::stringstream s(line);
  for (std::string c; std::getline(s, c, ',');) {
    if (std::find(known.begin(), known.end(), c) == known.end())
      throw OutputError(path + ": column '" + c + "' is not one this build writes" +
                        (lagrangian ? "" : " (a ppo_lagrangian run's file?)"));
    if (std::find(cols.begin(), cols.end(), c) != cols.end())
      throw OutputError(path + ": column '" + c + "' appears twice");
    cols.push_back(c);
  }
  return cols;
}

ProgressLog::ProgressLog(const std::string& path, int keep_rows, bool lagrangian) : path_(path) {
  const std::vector<std::string>& all = progress_columns(lagrangian);
  row_size_ = all.size();
  columns_ = keep_rows >= 0 ? read_progress_header(path, lagrangian) : all;
  for (const std::string& c : columns_)
    source_.push_back(static_cast<std::size_t>(std::find(all.begin(), all.end(), c) - all.begin()));
  if (keep_rows >= 0) {
    std::ifstream in(path);
    std::string line, kept;
    int rows = -1;
    while (rows < keep_rows && std::getline(in, line)) {
      kept += line + "\n";
      ++rows;
    }
    if (rows < keep_rows) throw std::runtime_error(path + ": has fewer rows than the checkpoint's updates");
    AtomicFile f(path, true);
    f.stream() << kept;
    f.commit();
    out_.open(path, std::ios::app);
  } else {
    std::string header;
    for (std::size_t i = 0; i < columns_.size(); ++i) header += (i ? "," : "") + columns_[i];
    out_.open(path, std::ios::trunc);
    out_ << header << "\n";
  }
  if (!out_) throw std::runtime_error(path + ": cannot write");
  out_.flush();
}

std::vector<double> ProgressLog::append(const std::vector<double>& row) {
  if (row.size() != row_size_)
    throw std::logic_error(path_ + ": a row of " + std::to_string(row.size()) + " values for " +
                           std::to_string(row_size_) + " columns");
  std::vector<double> written;
  written.reserve(source_.size());
  for (std::size_t i : source_) written.push_back(row[i]);
  std::ostringstream s;
  s.precision(8);
  for (std::size_t i = 0; i < written.size(); ++i) s << (i ? "," : "") << written[i];
  out_ << s.str() << "\n";
  out_.flush();
  if (!out_) throw std::runtime_error(path_ + ": write failed");
  return written;
}

}  // namespace ir2l::rl
