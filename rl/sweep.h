// Sweeps over the Phase-2 (instinct) stage's config keys — the instinct reward's H
// (`instinct.hazard_punishment`) and D (`instinct.paper_d` / `instinct.activation_discount`) first
// of all — times seeds (docs/SWEEPS.md).
//
//   DIR/sweep.json                 the sweep's spec (preset text, grid, random ranges, seeds, shard)
//   DIR/phase1/                    ONE Phase-1 policy per sweep, shared by every trial
//   DIR/baseline/seed<k>/          the random baseline on Task Buttons, once per seed (the yardstick)
//   DIR/trials/<k1>=<v1>,...,seed=<k>/{phase2,transfer}/ + trial.json (the marker, written last)
//   DIR/sweep.csv                  one row per finished trial, rewritten atomically after each trial
//
// A trial = Phase 2 with the trial's settings (and seed) from DIR/phase1/best.bin, then IR²L
// transfer to Task Buttons with that instinct. Every setting is checked (apply_setting + validate
// on a scratch config) before anything is written. Running the same sweep again skips finished
// trials and continues unfinished ones from their last checkpoint (a trial folder that has none to
// continue from is redone); a DIR holding another sweep is refused untouched. A grid key
// that Phase 2 never reads (hazard_penalty, instinct.deterministic_instinct) goes to the trial's
// transfer run instead.
//
// Sources: rl/sweep_spec.cc (spec, trials, sweep files, shards, stage configs), rl/sweep_table.cc
// (sweep.csv), rl/sweep_session.cc (SweepSession, run_sweep), rl/sweep_merge.cc (--merge); the
// preset is read by rl/experiment_preset.h, as for the pipeline.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace ir2l::rl {

class TrainObserver;  // rl/trainer.h

struct SweepOptions {
  std::string preset;               // name (data/experiments/NAME.toml) or file
  std::vector<std::string> grid;    // "KEY=v1,v2,..." (cartesian product, in the order given)
  std::vector<std::string> random;  // "KEY=lo:hi" (uniform; integer keys rounded)
  int random_trials = 0;            // points drawn from `random` (required with it)
  std::uint64_t random_seed = 1;    // the draw's seed (part of the spec)
  int seeds = 1;                    // trial seeds 1..seeds
  std::string target = "buttons";   // the transfer task of every trial and baseline: buttons | push
  std::string out_dir;
  int jobs = 0;             // worker threads; 0: cores / threads per trial
  int threads = 0;          // the cores to use in all (jobs x threads per trial); 0: all
  bool overwrite = false;   // delete a sweep folder in DIR (same or another sweep) and start afresh
  std::string shard;        // "k/n": the k-th slice (1-based) of the trial list; "" = all
  int max_trials = -1;      // tests: start at most this many trials, then stop (a simulated kill)
  double stop_after_s = 0;  // > 0: past it no job starts and running ones stop after their update
  // optional: an observer for each run trained (not one reused), made with the run's folder
  std::function<std::unique_ptr<TrainObserver>(const std::string& run_dir)> observer_factory;
  std::string git_revision = "unknown";
  bool quiet = false;
};

struct SweepReport {
  int trials_total = 0;    // in this shard
  int trials_run = 0;      // trained in this invocation
  int trials_skipped = 0;  // already finished (marker present)
  bool stopped = false;    // stop_after_s ran out, or a stop request came, before every job finished
  std::string csv_path;
};

// one trial: its settings (key, value text) in grid order, and its seed
struct SweepTrial {
  std::vector<std::pair<std::string, std::string>> settings;
  std::uint64_t seed = 1;
  std::string name() const;  // "k1=v1,k2=v2,seed=<seed>"
};

// the trial list of the options (checked: unknown keys, malformed values, empty grids, bad shard);
// throws ConfigError naming the key
std::vector<SweepTrial> sweep_trials(const SweepOptions& opt);

// reads a sweep file (TOML) into o — `[sweep]` preset, seeds, trials, random_seed, jobs;
// `[[grid]]` key, values; `[[random]]` key, lo, hi — appending its grid and random ranges before
// the ones already in o (command-line flags add to the file). Throws ConfigError naming file and line.
void load_sweep_file(const std::string& path, SweepOptions& o);

// parses "k/n" (1 <= k <= n); throws ConfigError
std::pair<int, int> parse_shard(const std::string& s);

// One invocation of a sweep as named jobs, for a scheduler: run_sweep's worker threads or the MPI
// work queue (apps/sweep_mpi.cc, `ir2l sweep --mpi`). The jobs are "phase1", "baseline/seed<k>" and
// the pending trials (by name); a trial starts only after "phase1" has finished. Any thread or
// process that shares DIR can run any job: the sweep's state is in DIR, never in memory.
class SweepSession {
 public:
  // checks the options and every trial's configs (ConfigError naming the key); touches no file
  explicit SweepSession(const SweepOptions& opt);
  ~SweepSession();
  SweepSession(const SweepSession&) = delete;
  SweepSession& operator=(const SweepSession&) = delete;

  int threads_per_trial() const;  // the largest `threads` of the stage configs (>= 1)
  // the folder: created, or checked to hold this sweep (resume; OutputError if not) or replaced
  // (--overwrite); writes sweep.json; then lists the jobs still to do and prints the summary line,
  // `workers` saying how they run ("2 jobs x 1 threads")
  void prepare(const std::string& workers);
  struct Job {
    std::string name;
    bool after_phase1 = false;  // a trial
  };
  const std::vector<Job>& jobs() const;  // after prepare: Phase 1, the baselines, the pending trials
  // runs one job: Phase 1 or a baseline reused / resumed / trained; a trial's Phase 2 and transfer
  // run resumed from their checkpoints or trained (a trial folder without a checkpoint to continue
  // is redone from scratch), its marker (trial.json) written last, atomically. At the time limit
  // (SweepOptions::stop_after_s) or on a stop request the job ends unfinished after the update in
  // progress (job_finished is then false). Throws on failure. Needs no prepare(). Returns true
  // when the job was a finished run reused as it was.
  bool run_job(const std::string& name) const;
  bool job_finished(const std::string& name) const;  // final_eval.json; a trial: its marker
  // the env samples the job trains (updates x worlds x steps per update, Phase 2 + transfer for a
  // trial): the weights of the overall ETA
  double job_samples(const std::string& name) const;
  // the scheduler's bookkeeping once a job has finished (thread-safe): a trial is counted, the table
  // rewritten and its line printed
  void job_done(const std::string& name);
  void write_table();    // sweep.csv from the run folders (atomically); thread-safe
  SweepReport finish();  // the last table and the closing line (or how to continue a stopped sweep)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// the whole sweep on `jobs` threads: SweepSession + prepare + run_job_pool
SweepReport run_sweep(const SweepOptions& opt);

// combines shard folders of one sweep (identical sweep.json but for the shard) into out_dir:
// copies phase1, baselines and trial folders and writes sweep.json and sweep.csv
void merge_sweeps(const std::vector<std::string>& dirs, const std::string& out_dir, bool overwrite);

// the table of a sweep folder: columns (swept keys, seed, figures, wall_s, run_folder) and one row
// of value texts per finished trial, from the run folders (what sweep.csv holds)
struct SweepTable {
  std::vector<std::string> columns;
  std::size_t swept = 0;  // the first `swept` columns are the swept keys
  std::vector<std::vector<std::string>> rows;
};
SweepTable sweep_table(const std::string& dir);

// the CSV text of a sweep folder (rows of finished trials, from their run folders); tests
std::string sweep_csv(const std::string& dir);

}  // namespace ir2l::rl
