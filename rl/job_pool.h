// Independent training runs on a few worker threads (the pipeline's stages and runs, a sweep's
// trials): each job starts once the jobs it depends on are done, the ready job of highest priority
// first (in list order among equals); after the first failure no new job starts, and the failure is
// rethrown naming the job, with the job's own exception nested in it (std::nested_exception), so that
// a caller can tell bad input from a failure while running.
#pragma once

#include <chrono>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rl/train_config.h"

namespace ir2l::rl {

struct PoolJob {
  std::string name;
  std::vector<int> deps;  // indices of jobs that must finish first
  std::function<void()> run;
  std::exception_ptr error;  // set when run() threw
  int priority = 0;          // e.g. a run to resume before those not started
};

// `what` starts the error message: "<what> <name> failed: <error>"; it is a std::runtime_error with
// the job's exception nested
void run_job_pool(std::vector<PoolJob>& jobs, int workers, const std::string& what);

// A run folder is reused when finished (final_eval.json), resumed from its checkpoint when
// interrupted, else trained fresh. Returns true when it was reused. Past `deadline` or after a stop
// request (rl/stop_request.h) an unfinished run is not started, and a running one stops after the
// update that crosses it (TrainOptions::deadline): the folder is then left unfinished, to be resumed.
// A folder whose progress.csv records updates but that has neither final_eval.json nor checkpoint.bin
// (say, copied without its checkpoint) is refused (common/atomic_file.h's OutputError naming the
// missing checkpoint) instead of trained again over the recorded files: the caller removes it to
// train the run again. `observer_factory` (optional) makes an observer for a run it trains, with the
// run's folder.
class TrainObserver;
using ObserverFactory = std::function<std::unique_ptr<TrainObserver>(const std::string& run_dir)>;
bool train_or_resume(const TrainConfig& cfg, const std::string& dir, const std::string& label,
                     const std::string& git_revision, const ObserverFactory& observer_factory = {},
                     std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max());

// a stop request came or `deadline` has passed: no run starts (train_or_resume says so when asked)
bool no_new_runs(std::chrono::steady_clock::time_point deadline);

// the updates that an unfinished run folder's progress.csv records without a checkpoint.bin to
// continue them (0 when the run is finished, has its checkpoint, or recorded none)
int updates_without_checkpoint(const std::string& dir);

}  // namespace ir2l::rl
