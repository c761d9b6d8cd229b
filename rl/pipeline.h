// The whole experiment of docs/MODEL.md §8 from one preset (data/experiments/*.toml, read by
// rl/experiment_preset.h), in stages:
//   phase1    policy on Task Goal (fixed buttons, no hazard penalty)            -> phase1/best.bin
//   phase2    instinct on Task Goal with the frozen Phase-1 policy, reward r_I  -> phase2/checkpoint.bin
//   pretrain  policy on Task Goal (random buttons) with r~ − H_t·h (H_t = 1)     -> pretrain/checkpoint.bin
//   transfer  per target (buttons, push), method and seed: ir2l (random policy + frozen instinct),
//             random (policy alone), pretrained (policy from pretrain), reward r* with the target's H_t;
//             lagrangian (policy alone, PPO-Lagrangian: reward r~, the hazard h as the constraint's cost)
// Independent runs go to `jobs` worker threads (each run single-threaded unless the preset says
// otherwise). A run folder with final_eval.json is reused (its config.toml must be this
// experiment's), one with a checkpoint is resumed. A folder whose methods are a subset of the
// preset's continues: the added methods' runs are new (pipeline.json is widened).
//
// A subset (`only`, `shard`) runs just those runs into a folder of the same experiment (new, or
// holding earlier stages, e.g. copied from another machine): a stage it needs that is not selected
// must be finished there — final_eval.json, config.toml (this experiment's) and the one checkpoint
// the later runs start from (weights are enough: the optimizer moments are not read). Shards of the
// transfer runs can run on several machines at once; gathering their folders into one and running
// again (or `--resume`) writes the summary.
//
// Once every run is finished, writes DIR/summary.json (per method and target: cumulative training
// collisions, final evaluation reward mean/median/quartiles over all evaluation episodes of all
// seeds, evaluation collisions, wall time; per target and baseline the "statistics" block: medians
// and quartiles over seeds, the Mann–Whitney U test and Cliff's delta, rl/stats.h).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rl/experiment_preset.h"
#include "rl/trainer.h"

namespace ir2l::rl {

struct PipelineOptions {
  std::string preset;             // a name (data/experiments/NAME.toml) or a file path
  std::vector<std::string> sets;  // "SECTION.KEY=VALUE" overrides (ExperimentPreset::set)
  std::string out_dir;
  int jobs = 0;     // runs in parallel; 0: the preset's [pipeline].jobs, else threads / threads per run
  int threads = 0;  // the cores to use in all (jobs x each run's `threads`); 0: all
  bool overwrite = false;
  bool resume = false;
  // a time limit in seconds from the start (0: none): past it no run starts, and running runs stop
  // after their current update with a checkpoint; the folder is then continued with --resume
  double stop_after_s = 0;
  // a subset: selectors (pipeline_selectors_help()) and "k/n", the k-th slice of the selected
  // transfer runs (all of them when `only` is empty)
  std::vector<std::string> only;
  std::string shard;
  std::string git_revision = "unknown";
  // optional: an observer for each run that trains (metrics.h5 ...), made in the run's worker
  // thread with the run folder; reused finished runs get none
  std::function<std::unique_ptr<TrainObserver>(const std::string& run_dir)> observer_factory;
};

// one run of the pipeline: a stage (method and target empty) or a transfer run
struct PipelineRun {
  std::string name, dir, method, target;
  std::uint64_t seed = 0;
  std::string selector;   // "phase1", "transfer:ir2l:buttons:3"
  bool finished = false;  // final_eval.json is there (after this invocation)
};

struct PipelineReport {
  std::vector<PipelineRun> runs;  // every run of the experiment
  int selected = 0, trained = 0;  // runs this invocation was asked for / trained
  bool complete = false;          // every run finished: summary.json is up to date
  bool stopped = false;           // stop_after_s ran out, or a stop request came, before every selected run finished
  std::string summary_path;       // "" while incomplete
};

// the --only selectors, for --help
std::string pipeline_selectors_help();

// One invocation of the pipeline as named jobs, for a scheduler: run_pipeline's worker threads or
// the MPI work queue (apps/sweep_mpi.cc, `ir2l pipeline --mpi`). The jobs are the selected runs
// (by name: "phase1", "buttons/ir2l/seed3", ...), each after the selected runs it starts from
// (`deps`, indices into jobs()). Any thread or process that shares DIR can run any job: the
// pipeline's state is in DIR, never in memory.
class PipelineSession {
 public:
  // reads the preset and checks every run's config and the selection; touches no file
  explicit PipelineSession(const PipelineOptions& opt);
  ~PipelineSession();
  PipelineSession(const PipelineSession&) = delete;
  PipelineSession& operator=(const PipelineSession&) = delete;

  int workers() const;          // --jobs, else the preset's jobs, else threads / threads_per_run()
  int threads_per_run() const;  // the largest `threads` of the runs (>= 1)
  // checks the folder (the same experiment; the stages the selection starts from) and prepares it
  // (pipeline.toml, pipeline.json); prints the summary line, `workers` saying how the runs run
  void prepare(const std::string& workers);
  struct Job {
    std::string name;
    std::vector<int> deps;
  };
  const std::vector<Job>& jobs() const;
  double job_samples(const std::string& name) const;  // the weights of the overall ETA
  // trains, resumes or reuses the run; throws on failure; true when it was reused. Needs no prepare().
  bool run_job(const std::string& name) const;
  void job_done(const std::string& name, bool trained);  // the scheduler's bookkeeping (thread-safe)
  bool job_finished(const std::string& name) const;      // its final_eval.json is there
  // stopped part-way: its checkpoint.bin is there, no final_eval.json (the pool resumes it first)
  bool job_stopped(const std::string& name) const;
  // summary.json once every run of the experiment is finished
  PipelineReport finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// runs (or reuses) the selected runs; writes DIR/summary.json once all are finished
PipelineReport run_pipeline(const PipelineOptions& opt);

}  // namespace ir2l::rl
