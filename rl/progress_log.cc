#include "rl/progress_log.h"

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
                                                "Metrics/TrainCollisions",
                                                "Metrics/CumCollisions",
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

ProgressLog::ProgressLog(const std::string& path, int keep_rows, bool lagrangian) : path_(path) {
  std::string header;
  const std::vector<std::string>& columns = progress_columns(lagrangian);
  for (std::size_t i = 0; i < columns.size(); ++i) header += (i ? "," : "") + columns[i];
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
    out_.open(path, std::ios::trunc);
    out_ << header << "\n";
  }
  if (!out_) throw std::runtime_error(path + ": cannot write");
  out_.flush();
}

void ProgressLog::append(const std::vector<double>& row) {
  std::ostringstream s;
  s.precision(8);
  for (std::size_t i = 0; i < row.size(); ++i) s << (i ? "," : "") << row[i];
  out_ << s.str() << "\n";
  out_.flush();
  if (!out_) throw std::runtime_error(path_ + ": write failed");
}

}  // namespace ir2l::rl
