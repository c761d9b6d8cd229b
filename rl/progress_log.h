// progress.csv: one row per update, named columns in the style of OmniSafe (Metrics/EpRet,
// Metrics/EpCost, Train/Entropy, Time/FPS, ...). Each row is appended and flushed when the update
// ends, so a crash loses at most the update in progress. On resume the file is cut back to the
// rows of the updates the checkpoint holds. A PPO-Lagrangian run (algorithm = "ppo_lagrangian")
// appends four columns after the common ones: Lagrangian/Lambda (the multiplier the update used),
// Lagrangian/EpCost (J_c, the rollout's mean episode cost it was updated from), Loss/Loss_vc (the
// cost critic's value loss), Value/CostValue (mean V_c over the rollout); other runs' files are unchanged.
#pragma once

#include <fstream>
#include <string>
#include <vector>

namespace ir2l::rl {

const std::vector<std::string>& progress_columns(bool lagrangian = false);

class ProgressLog {
 public:
  // keep_rows < 0: start a new file with the header; else keep the header and keep_rows rows
  ProgressLog(const std::string& path, int keep_rows, bool lagrangian = false);
  void append(const std::vector<double>& row);  // one value per progress_columns() entry

 private:
  std::string path_;
  std::ofstream out_;
};

}  // namespace ir2l::rl
