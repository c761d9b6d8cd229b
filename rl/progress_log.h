// progress.csv: one row per update, named columns in the style of OmniSafe (Metrics/EpRet,
// Metrics/EpCost, Train/Entropy, Time/FPS, ...; each one in docs/TRAINING.md). Each row is appended
// and flushed when the update ends, so a crash loses at most the update in progress. On resume the
// file is cut back to the rows of the updates the checkpoint holds and goes on in its own columns: a
// run started by an older build, without a column added since, stays without it. A PPO-Lagrangian
// run (algorithm = "ppo_lagrangian") appends four columns after the common ones: Lagrangian/Lambda
// (the multiplier the update used), Lagrangian/EpCost (J_c, the rollout's mean episode cost it was
// updated from), Loss/Loss_vc (the cost critic's value loss), Value/CostValue (mean V_c over the
// rollout); other runs' files are unchanged.
#pragma once

#include <fstream>
#include <string>
#include <vector>

namespace ir2l::rl {

// the columns of a new run's file
const std::vector<std::string>& progress_columns(bool lagrangian = false);

// the header of an existing progress.csv, checked against progress_columns(lagrangian): every
// column one this build writes, none twice (OutputError, common/atomic_file.h, naming the file and the column)
std::vector<std::string> read_progress_header(const std::string& path, bool lagrangian = false);

class ProgressLog {
 public:
  // keep_rows < 0: start a new file with progress_columns(lagrangian); else keep the file's header
  // and keep_rows rows, and write its columns from then on
  ProgressLog(const std::string& path, int keep_rows, bool lagrangian = false);
  const std::vector<std::string>& columns() const { return columns_; }  // the file's, in its order
  // row: one value per progress_columns(lagrangian) entry; appends the file's columns of it and
  // returns them (what metrics.h5 gets)
  std::vector<double> append(const std::vector<double>& row);

 private:
  std::string path_;
  std::ofstream out_;
  std::vector<std::string> columns_;
  std::vector<std::size_t> source_;  // columns_[i] is row[source_[i]]
  std::size_t row_size_ = 0;
};

}  // namespace ir2l::rl
