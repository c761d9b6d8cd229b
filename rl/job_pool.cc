#include "rl/job_pool.h"

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "common/atomic_file.h"
#include "rl/stop_request.h"
#include "rl/trainer.h"

namespace ir2l::rl {

void run_job_pool(std::vector<PoolJob>& jobs, int workers, const std::string& what) {
  std::mutex mu;
  std::condition_variable cv;
  std::vector<int> state(jobs.size(), 0);  // 0 waiting, 1 running, 2 done
  bool failed = false;
  auto worker = [&] {
    for (;;) {
      std::size_t pick = jobs.size();
      {
        std::unique_lock<std::mutex> lock(mu);
        for (;;) {
          if (failed) return;
          bool any_waiting = false;
          for (std::size_t i = 0; i < jobs.size(); ++i)
            if (state[i] == 0) {
              any_waiting = true;
              bool ready = true;
              for (int d : jobs[i].deps) ready = ready && state[static_cast<std::size_t>(d)] == 2;
              if (ready && (pick == jobs.size() || jobs[i].priority > jobs[pick].priority)) pick = i;
            }
          if (pick < jobs.size() || !any_waiting) break;
          cv.wait(lock);
        }
        if (pick == jobs.size()) return;
        state[pick] = 1;
      }
      try {
        jobs[pick].run();
      } catch (...) {
        jobs[pick].error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mu);
        state[pick] = 2;
        if (jobs[pick].error) failed = true;
      }
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int w = 0; w < workers; ++w) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  for (const PoolJob& j : jobs) {
    if (!j.error) continue;
    const std::string failed_job = what + " " + j.name + " failed: ";
    try {
      std::rethrow_exception(j.error);
    } catch (const std::exception& e) {
      const std::string w = e.what();
      std::throw_with_nested(std::runtime_error(failed_job + (w.empty() ? "unknown error" : w)));
    } catch (...) {
      std::throw_with_nested(std::runtime_error(failed_job + "unknown error"));
    }
  }
}

bool no_new_runs(std::chrono::steady_clock::time_point deadline) {
  return stop_requested() || std::chrono::steady_clock::now() >= deadline;
}

bool train_or_resume(const TrainConfig& cfg, const std::string& dir, const std::string& label,
                     const std::string& git_revision, const ObserverFactory& observer_factory,
                     std::chrono::steady_clock::time_point deadline) {
  namespace fs = std::filesystem;
  const fs::path d(dir);
  if (fs::exists(d / "final_eval.json")) return true;
  if (no_new_runs(deadline)) {
    std::printf("[%s] not started: %s\n", label.c_str(), stop_requested() ? "interrupted" : "past the time limit");
    std::fflush(stdout);
    return false;
  }
  if (const int lost = updates_without_checkpoint(dir); lost > 0)
    throw OutputError((d / "checkpoint.bin").string() + ": missing: the run recorded " + std::to_string(lost) +
                      " updates (progress.csv) and cannot continue without it; refusing to train it again over them");
  TrainOptions o;
  o.out_dir = dir;
  o.git_revision = git_revision;
  o.label = label;
  o.resume = fs::exists(d / "checkpoint.bin");
  o.overwrite = !o.resume;
  const std::unique_ptr<TrainObserver> observer = observer_factory ? observer_factory(dir) : nullptr;
  o.observer = observer.get();
  o.deadline = deadline;
  train(cfg, o);
  return false;
}

int updates_without_checkpoint(const std::string& dir) {
  const std::filesystem::path d(dir);
  if (std::filesystem::exists(d / "final_eval.json") || std::filesystem::exists(d / "checkpoint.bin")) return 0;
  std::ifstream in(d / "progress.csv");
  int lines = 0;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) ++lines;
  return std::max(0, lines - 1);  // the header
}

}  // namespace ir2l::rl
