#include "rl/overall_progress.h"

#include <cstdio>
#include <stdexcept>

namespace ir2l::rl {

std::string format_duration(double s) {
  char b[32];
  if (s >= 3600)
    std::snprintf(b, sizeof b, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  else if (s >= 60)
    std::snprintf(b, sizeof b, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  else
    std::snprintf(b, sizeof b, "%.0fs", s);
  return b;
}

OverallProgress::OverallProgress(std::vector<double> samples_per_run)
    : samples_(std::move(samples_per_run)), done_(samples_.size(), false) {
  for (double s : samples_) total_ += s;
}

std::string OverallProgress::done(int index, const std::string& name, bool trained, double elapsed_s) {
  std::lock_guard<std::mutex> lock(mu_);
  if (index < 0 || static_cast<std::size_t>(index) >= samples_.size() || done_[static_cast<std::size_t>(index)])
    throw std::logic_error("OverallProgress::done: run " + std::to_string(index) + " unknown or reported twice");
  const double s = samples_[static_cast<std::size_t>(index)];
  done_[static_cast<std::size_t>(index)] = true;
  ++runs_done_;
  done_samples_ += s;
  if (trained) trained_samples_ += s;
  const double left = total_ - done_samples_;
  std::string eta;
  if (runs_done_ == static_cast<int>(samples_.size()))
    eta = "all done";
  else if (trained_samples_ > 0 && elapsed_s > 0)
    eta = "ETA " + format_duration(left / (trained_samples_ / elapsed_s));
  else
    eta = "ETA after the first trained run";
  char b[256];
  std::snprintf(b, sizeof b, " | %.3g of %.3g env samples (%.1f %%) | elapsed %s | ", done_samples_, total_,
                total_ > 0 ? 100.0 * done_samples_ / total_ : 100.0, format_duration(elapsed_s).c_str());
  return "run " + std::to_string(runs_done_) + "/" + std::to_string(samples_.size()) + " done (" + name + ")" + b + eta;
}

}  // namespace ir2l::rl
