// Progress over a set of training runs (a pipeline's stages and transfers, a sweep's jobs): runs
// done, env samples done, and an ETA for the rest from the rate of the runs this process trained.
// The per-update status line of train() gives a run's own ETA; this one answers "when is the
// whole experiment done". Thread-safe: the pipeline's worker threads report to one instance.
#pragma once

#include <mutex>
#include <string>
#include <vector>

namespace ir2l::rl {

// "42s", "3m07s", "2h05m"
std::string format_duration(double seconds);

class OverallProgress {
 public:
  // one entry per run: the env samples it trains (updates x worlds x steps per update)
  explicit OverallProgress(std::vector<double> samples_per_run);

  double total_samples() const { return total_; }

  // run `index` finished at `elapsed_s` since the start; `trained` is false for a run that was
  // finished before this process started (reused: it counts as done but says nothing about the
  // rate). Returns the status line, e.g.
  // "run 4/21 done (phase2) | 1.6e+05 of 7.04e+05 env samples (22.7 %) | elapsed 2s | ETA 6s"
  std::string done(int index, const std::string& name, bool trained, double elapsed_s);

 private:
  std::mutex mu_;
  std::vector<double> samples_;
  std::vector<bool> done_;
  double total_ = 0, done_samples_ = 0, trained_samples_ = 0;
  int runs_done_ = 0;
};

}  // namespace ir2l::rl
