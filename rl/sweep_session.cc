// ir2l sweep's jobs and folder: SweepSession (the jobs any thread or MPI rank can run) and
// run_sweep on worker threads (rl/sweep_internal.h).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>
#include <vector>

#include "common/atomic_file.h"
#include "common/dir_lock.h"
#include "rl/job_pool.h"
#include "rl/overall_progress.h"
#include "rl/stop_request.h"
#include "rl/sweep_internal.h"
#include "rl/trainer.h"

namespace ir2l::rl {
namespace {
using namespace sweep_detail;

bool finished_run(const fs::path& dir) { return fs::exists(dir / "final_eval.json"); }
// a trial's run folder that can go on: finished, or stopped with its checkpoint
bool continuable(const fs::path& dir) { return finished_run(dir) || fs::exists(dir / "checkpoint.bin"); }

}  // namespace

using namespace sweep_detail;

struct SweepSession::Impl {
  SweepOptions opt;
  SweepPreset preset;
  Spec spec;
  fs::path out;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  std::vector<SweepTrial> mine;  // this shard's trials
  int tpt = 1;
  std::vector<Job> jobs;
  SweepReport rep;
  int n_pending = 0;
  std::mutex mu;  // the table and the counter
  explicit Impl(const SweepOptions& o) : opt(o), preset(o.preset), spec(make_spec(o, preset)), out(o.out_dir) {}
  const SweepTrial* trial(const std::string& name) const {
    for (const SweepTrial& t : mine)
      if (t.name() == name) return &t;
    return nullptr;
  }
};

SweepSession::SweepSession(const SweepOptions& opt) {
  if (opt.out_dir.empty()) throw ConfigError("--out is required");
  if (opt.preset.empty()) throw ConfigError("--preset is required");
  int shard_k = 1, shard_n = 1;
  if (!opt.shard.empty()) std::tie(shard_k, shard_n) = parse_shard(opt.shard);
  if (opt.stop_after_s < 0) throw ConfigError("--stop-after: expected a duration > 0");
  impl_ = std::make_unique<Impl>(opt);
  Impl& s = *impl_;
  if (opt.stop_after_s > 0)
    s.deadline = s.t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(opt.stop_after_s));
  for (std::size_t i = 0; i < s.spec.trials.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(shard_n)) == shard_k - 1) s.mine.push_back(s.spec.trials[i]);
  s.tpt = std::max({phase1_config(s.preset).threads, phase2_config(s.preset, s.out, s.spec.trials.front()).threads,
                    transfer_config(s.preset, 1, "", s.opt.target).threads, 1});
}

SweepSession::~SweepSession() = default;

int SweepSession::threads_per_trial() const { return impl_->tpt; }

void SweepSession::prepare(const std::string& workers) {
  Impl& s = *impl_;
  const SweepOptions& opt = s.opt;
  // the folder: new, the same sweep (resume), or refused
  const fs::path spec_path = s.out / "sweep.json";
  if (!is_empty_dir(s.out)) {
    if (!fs::exists(spec_path))
      throw OutputError(opt.out_dir + ": exists and is not a sweep folder (no sweep.json); refusing to touch it");
    json old;
    try {
      old = read_json(spec_path);
    } catch (const std::exception& e) {
      throw OutputError(spec_path.string() + ": unreadable (" + e.what() + ")");
    }
    if (opt.overwrite) {
      fs::remove_all(s.out);  // a sweep folder (same or another sweep): start afresh
    } else if (identity(old) != identity(s.spec.doc)) {
      throw OutputError(opt.out_dir + ": holds a different sweep (its sweep.json differs in '" +
                        spec_difference(old, s.spec.doc) + "'); use another --out or pass --overwrite to replace it");
    }
  }
  fs::create_directories(s.out / "trials");
  if (!fs::exists(spec_path)) write_atomic(spec_path, s.spec.doc.dump(2) + "\n");

  s.rep.trials_total = static_cast<int>(s.mine.size());
  s.rep.csv_path = (s.out / "sweep.csv").string();
  std::vector<const SweepTrial*> pending;
  for (const SweepTrial& t : s.mine) {
    if (fs::exists(s.out / "trials" / t.name() / "trial.json")) {
      ++s.rep.trials_skipped;
      continue;
    }
    if (opt.max_trials >= 0 && static_cast<int>(pending.size()) >= opt.max_trials) continue;
    pending.push_back(&t);
  }
  // phase1 is needed by unfinished trials; baselines for every seed of this shard
  if (!pending.empty()) s.jobs.push_back({"phase1", false});
  std::set<std::uint64_t> seeds;
  for (const SweepTrial& t : s.mine) seeds.insert(t.seed);
  for (std::uint64_t k : seeds) s.jobs.push_back({"baseline/seed" + std::to_string(k), false});
  for (const SweepTrial* t : pending) s.jobs.push_back({t->name(), true});
  s.n_pending = static_cast<int>(pending.size());
  if (!opt.quiet) {
    const TrainConfig c2 = phase2_config(s.preset, s.out, s.spec.trials.front());
    const bool paper = c2.instinct.reward_form == "paper";
    const auto& keys = s.spec.keys;
    const bool form_swept = std::find(keys.begin(), keys.end(), "instinct.reward_form") != keys.end();
    for (const std::string& k : keys)
      if (!form_swept && ((k == "instinct.paper_d" && !paper) ||
                          (paper && (k == "instinct.activation_discount" || k == "instinct.reward_scale" ||
                                     k == "instinct.episode_length"))))
        std::printf(
            "sweep: note: '%s' has no effect with instinct.reward_form = \"%s\" (sweep instinct.reward_form too)\n",
            k.c_str(), c2.instinct.reward_form.c_str());
    for (const std::string& k : keys)
      if (transfer_only(k))
        std::printf("sweep: note: Phase 2 does not read '%s': each trial's transfer run gets it%s\n", k.c_str(),
                    k == "hazard_penalty" ? " (the baseline keeps the preset's)" : "");
    std::printf("sweep %s: %zu trials%s, %d finished, %d to run, %s, out %s\n", s.preset.path().c_str(), s.mine.size(),
                opt.shard.empty() ? "" : (" (shard " + opt.shard + ")").c_str(), s.rep.trials_skipped, s.n_pending,
                workers.c_str(), opt.out_dir.c_str());
    std::fflush(stdout);
  }
}

const std::vector<SweepSession::Job>& SweepSession::jobs() const { return impl_->jobs; }

double SweepSession::job_samples(const std::string& name) const {
  const Impl& s = *impl_;
  if (name == "phase1") return phase1_config(s.preset).total_samples();
  const std::string base = "baseline/seed";
  if (name.rfind(base, 0) == 0)
    return transfer_config(s.preset, std::stoull(name.substr(base.size())), "", s.opt.target).total_samples();
  const SweepTrial* t = s.trial(name);
  if (!t) throw ConfigError("sweep: no job '" + name + "' in this sweep");
  return phase2_config(s.preset, s.out, *t).total_samples() +
         trial_transfer_config(s.preset, *t, "", s.opt.target).total_samples();
}

bool SweepSession::run_job(const std::string& name) const {
  const Impl& s = *impl_;
  // a run: reused when finished, resumed from its checkpoint, else trained
  const auto run = [&s](const TrainConfig& cfg, const fs::path& dir, const std::string& label) {
    return train_or_resume(cfg, dir.string(), label, s.opt.git_revision, s.opt.observer_factory, s.deadline);
  };
  if (name == "phase1") return run(phase1_config(s.preset), s.out / "phase1", "phase1");
  const std::string base = "baseline/seed";
  if (name.rfind(base, 0) == 0)
    return run(transfer_config(s.preset, std::stoull(name.substr(base.size())), "", s.opt.target), s.out / name, name);
  const SweepTrial* t = s.trial(name);
  if (!t) throw ConfigError("sweep: no job '" + name + "' in this sweep");
  const auto s0 = std::chrono::steady_clock::now();
  const fs::path td = s.out / "trials" / name, p2_dir = td / "phase2", tr_dir = td / "transfer";
  const TrainConfig c2 = phase2_config(s.preset, s.out, *t);
  const TrainConfig ct = trial_transfer_config(s.preset, *t, (p2_dir / "checkpoint.bin").string(), s.opt.target);
  // past the time limit or on a stop request a trial not begun is not started (train_or_resume says so)
  if (!fs::exists(td) && no_new_runs(s.deadline)) return run(c2, p2_dir, name + " phase2");
  // one process per trial: another sweep in this folder must not clear it under this one
  fs::create_directories(td);
  DirLock lock;
  if (!lock.try_lock(td.string()))
    throw OutputError(td.string() + ": in use: another process is running this trial (one at a time)");
  // an unfinished trial goes on from the checkpoint of the run it stopped in; what cannot go on (a
  // run killed before its first checkpoint, a transfer run whose Phase 2 is unfinished) is redone
  if (!continuable(p2_dir)) {
    std::vector<fs::path> stale;
    for (const fs::directory_entry& e : fs::directory_iterator(td)) stale.push_back(e.path());
    for (const fs::path& p : stale) fs::remove_all(p);
  } else if (!finished_run(p2_dir) || !continuable(tr_dir)) {
    fs::remove_all(tr_dir);
  }
  run(c2, p2_dir, name + " phase2");
  if (!finished_run(p2_dir)) return false;  // stopped: no marker
  run(ct, tr_dir, name + " transfer");
  if (!finished_run(tr_dir)) return false;
  const EvalFigures tr = figures(tr_dir), p2 = figures(p2_dir);
  json settings = json::object();
  for (const auto& [k, v] : t->settings) settings[k] = v;
  const json marker = {{"name", name},
                       {"settings", settings},
                       {"seed", t->seed},
                       {"training_collisions", tr.collisions},
                       {"eval_reward_median", tr.median},
                       {"eval_reward_mean", tr.mean},
                       {"eval_collisions_mean", tr.cost},
                       {"phase2_training_collisions", p2.collisions},
                       {"phase2_eval_reward_median", p2.median},
                       {"wall_s", tr.wall + p2.wall},
                       {"sweep_wall_s",  // this invocation's part of the trial
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count()}};
  write_atomic(td / "trial.json", marker.dump(2) + "\n");  // the marker: written last
  return false;
}

bool SweepSession::job_finished(const std::string& name) const {
  const Impl& s = *impl_;
  if (s.trial(name)) return fs::exists(s.out / "trials" / name / "trial.json");
  return finished_run(s.out / name);  // phase1, baseline/seed<k>
}

void SweepSession::write_table() {
  std::lock_guard<std::mutex> lock(impl_->mu);
  write_atomic(impl_->out / "sweep.csv", csv_text(impl_->out, impl_->spec.doc));
}

void SweepSession::job_done(const std::string& name) {
  Impl& s = *impl_;
  if (!s.trial(name)) return;  // Phase 1, a baseline: in the table at the next trial or at the end
  const fs::path td = s.out / "trials" / name;
  const EvalFigures tr = figures(td / "transfer"), p2 = figures(td / "phase2");
  write_table();
  int k = 0;
  {
    std::lock_guard<std::mutex> lock(s.mu);
    k = ++s.rep.trials_run;
  }
  if (!s.opt.quiet)
    std::printf("sweep: trial %d/%d %s: training collisions %.0f, eval reward median %.4g (%.1f s)\n", k, s.n_pending,
                name.c_str(), tr.collisions, tr.median, tr.wall + p2.wall);
  std::fflush(stdout);
}

SweepReport SweepSession::finish() {
  Impl& s = *impl_;
  write_table();  // baselines that finished after the last trial
  for (const Job& j : s.jobs) s.rep.stopped = s.rep.stopped || !job_finished(j.name);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - s.t0).count();
  if (!s.opt.quiet && s.rep.stopped)
    std::printf("sweep: stopped %s after %.0f s (%d of %d trials finished); run the same command again to continue\n",
                stop_requested() ? "on an interrupt" : "at the time limit", wall,
                s.rep.trials_skipped + s.rep.trials_run, s.rep.trials_total);
  else if (!s.opt.quiet)
    std::printf("sweep done in %.0f s: %s\n", wall, s.rep.csv_path.c_str());
  std::fflush(stdout);
  return s.rep;
}

SweepReport run_sweep(const SweepOptions& opt) {
  SweepSession session(opt);
  // threads: per trial the larger of its runs' `threads`; jobs × threads <= cores
  const int tpt = session.threads_per_trial();
  if (opt.threads < 0)
    throw ConfigError("--threads: expected an integer >= 0 (got " + std::to_string(opt.threads) + ")");
  const int cores = opt.threads > 0 ? opt.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int max_jobs = std::max(1, cores / tpt);
  int workers = opt.jobs > 0 ? opt.jobs : max_jobs;
  if (workers > max_jobs) {
    std::printf("sweep: --jobs %d x %d threads per trial exceeds %d cores; using %d jobs\n", workers, tpt, cores,
                max_jobs);
    workers = max_jobs;
  }
  session.prepare(std::to_string(workers) + " jobs x " + std::to_string(tpt) + " threads");
  std::vector<PoolJob> pool;
  std::vector<double> samples;
  for (const SweepSession::Job& j : session.jobs()) samples.push_back(session.job_samples(j.name));
  OverallProgress progress(std::move(samples));
  const auto t0 = std::chrono::steady_clock::now();
  int phase1 = -1;
  for (const SweepSession::Job& j : session.jobs()) {
    if (j.name == "phase1") phase1 = static_cast<int>(pool.size());
    std::vector<int> deps;
    if (j.after_phase1 && phase1 >= 0) deps.push_back(phase1);
    const int index = static_cast<int>(pool.size());
    pool.push_back({j.name,
                    deps,
                    [&session, &progress, &opt, t0, index, name = j.name] {
                      const bool reused = session.run_job(name);
                      if (!session.job_finished(name)) return;  // stopped (it said so)
                      session.job_done(name);
                      const double elapsed =
                          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                      const std::string line = progress.done(index, name, !reused, elapsed);
                      if (!opt.quiet) std::printf("[sweep] %s\n", line.c_str());
                      std::fflush(stdout);
                    },
                    {}});
  }
  try {
    run_job_pool(pool, workers, "sweep run");
  } catch (...) {
    session.write_table();
    throw;
  }
  return session.finish();
}

}  // namespace ir2l::rl
