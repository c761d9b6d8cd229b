#include "rl/pipeline.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "rl/job_pool.h"
#include "rl/overall_progress.h"
#include "rl/pipeline_internal.h"
#include "rl/stop_request.h"
#include "rl/trainer.h"

namespace ir2l::rl {
namespace fs = std::filesystem;
using nlohmann::json;
using namespace pipeline_detail;

std::string pipeline_selectors_help() {
  return "phase1, phase2, pretrain, stages (all three), transfer (every transfer run), "
         "transfer:METHOD[:TARGET[:SEED]] (e.g. transfer:ir2l:buttons:3; '*' matches any)";
}

struct PipelineSession::Impl {
  PipelineOptions opt;
  ExperimentPreset preset;
  fs::path out;
  std::vector<RunJob> jobs;  // every run of the experiment
  std::vector<int> index;    // the selected runs (PipelineSession::jobs() order) -> jobs
  std::vector<PipelineSession::Job> queue;
  bool subset = false;
  int workers = 1;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  std::mutex mu;
  explicit Impl(const PipelineOptions& o) : opt(o), preset(o.preset), out(o.out_dir) {}
  RunJob& job(const std::string& name) {
    for (int k : index)
      if (jobs[static_cast<std::size_t>(k)].name == name) return jobs[static_cast<std::size_t>(k)];
    throw ConfigError("pipeline: no run '" + name + "' selected in this pipeline");
  }
};

PipelineSession::PipelineSession(const PipelineOptions& opt) : impl_(std::make_unique<Impl>(opt)) {
  Impl& s = *impl_;
  for (const std::string& kv : opt.sets) s.preset.set(kv);
  if (opt.out_dir.empty()) throw ConfigError("--out is required");
  // every run's config, checked before anything is written
  s.jobs = make_jobs(s.preset, s.out);
  validate_jobs(s.jobs, s.preset.path());
  select_jobs(s.jobs, opt, s.preset);
  s.subset = !opt.only.empty() || !opt.shard.empty();
  s.workers = default_jobs(opt, s.preset, s.jobs);
  std::vector<int> pos(s.jobs.size(), -1);
  for (std::size_t i = 0; i < s.jobs.size(); ++i) {
    const RunJob& j = s.jobs[i];
    if (!j.selected) continue;
    pos[i] = static_cast<int>(s.queue.size());
    PipelineSession::Job q{j.name, {}};
    for (int d : j.deps)
      if (pos[static_cast<std::size_t>(d)] >= 0) q.deps.push_back(pos[static_cast<std::size_t>(d)]);
    s.index.push_back(static_cast<int>(i));
    s.queue.push_back(std::move(q));
  }
}

PipelineSession::~PipelineSession() = default;

int PipelineSession::workers() const { return impl_->workers; }

int PipelineSession::threads_per_run() const {
  int t = 1;
  for (const RunJob& j : impl_->jobs) t = std::max(t, j.cfg.threads);
  return t;
}

const std::vector<PipelineSession::Job>& PipelineSession::jobs() const { return impl_->queue; }

double PipelineSession::job_samples(const std::string& name) const { return impl_->job(name).cfg.total_samples(); }

bool PipelineSession::run_job(const std::string& name) const {
  Impl& s = *impl_;
  const RunJob& j = s.job(name);
  const auto deadline = s.opt.stop_after_s > 0 ? s.t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                            std::chrono::duration<double>(s.opt.stop_after_s))
                                               : std::chrono::steady_clock::time_point::max();
  const bool reused = train_or_resume(j.cfg, j.dir, j.name, s.opt.git_revision, s.opt.observer_factory, deadline);
  if (reused) std::printf("[%s] reusing the finished run in %s\n", j.name.c_str(), j.dir.c_str());
  return reused;
}

bool PipelineSession::job_finished(const std::string& name) const { return finished(impl_->job(name)); }
bool PipelineSession::job_stopped(const std::string& name) const {
  const RunJob& j = impl_->job(name);
  return !finished(j) && fs::exists(fs::path(j.dir) / "checkpoint.bin");
}

void PipelineSession::job_done(const std::string& name, bool trained) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->job(name).trained = trained;
}

void PipelineSession::prepare(const std::string& workers) {
  Impl& s = *impl_;
  std::error_code ec;
  const bool exists = fs::exists(s.out, ec) && !fs::is_empty(s.out, ec);
  json widened;  // the folder's pipeline.json with the methods this preset adds
  if (exists && !s.opt.resume && !s.subset) {
    if (!s.opt.overwrite)
      throw OutputError(s.opt.out_dir + ": exists (pass --overwrite to replace it, --resume to continue)");
    if (!fs::exists(s.out / "pipeline.toml"))
      throw OutputError(s.opt.out_dir + ": exists and is not a pipeline folder; refusing to overwrite");
  } else if (exists) {
    widened = check_same_experiment(s.out, s.opt.out_dir, s.preset, s.jobs);
  }
  // a selected run that is finished must be this experiment's (else --overwrite redoes it); a run
  // it starts from that is not selected must be finished here, with the file it reads
  std::vector<const RunJob*> redo;
  if (exists && (s.opt.resume || s.subset))
    for (const RunJob& j : s.jobs) {
      if (!finished(j)) continue;
      std::string there, here;
      const std::string key = folder_difference(j, &there, &here);
      if (key.empty()) continue;
      if (j.selected && s.opt.overwrite && s.subset)
        redo.push_back(&j);
      else if (j.selected || s.subset)
        throw_foreign(j, key, there, here, s.preset.path());
    }
  for (const RunJob& j : s.jobs) {
    if (!j.selected) continue;
    for (int d : j.deps) {
      const RunJob& dep = s.jobs[static_cast<std::size_t>(d)];
      if (dep.selected) continue;
      const fs::path file = fs::path(dep.dir) / dep.reads;
      if (!finished(dep) || !fs::exists(file))
        throw ConfigError((finished(dep) ? file : fs::path(dep.dir) / "final_eval.json").string() + ": missing: run " +
                          j.name + " needs the finished " + dep.name + " stage (run --only " + dep.selector +
                          " first, or copy the " + dep.name + " folder of this experiment here)");
    }
  }

  // a selected run stopped part-way continues from its checkpoint: without one, its recorded files
  // are kept (--overwrite with --only for it trains it again)
  if (exists && !s.opt.overwrite)
    for (const RunJob& j : s.jobs) {
      const int updates = j.selected ? updates_without_checkpoint(j.dir) : 0;
      if (updates > 0)
        throw OutputError((fs::path(j.dir) / "checkpoint.bin").string() + ": missing: run " + j.name +
                          " stopped after update " + std::to_string(updates) +
                          " (progress.csv) and continues only from it (copy it here, or --only " + j.selector +
                          " --overwrite to train the run again)");
    }

  // the folder
  if (exists && !s.opt.resume && !s.subset) fs::remove_all(s.out);
  for (const RunJob* j : redo) fs::remove_all(j->dir);
  if (s.subset && s.opt.overwrite)
    for (const RunJob& j : s.jobs)
      if (j.selected) fs::remove_all(j.dir);
  fs::create_directories(s.out);
  if (!fs::exists(s.out / "pipeline.toml")) {
    AtomicFile f((s.out / "pipeline.toml").string(), true);
    f.stream() << "# preset " << s.preset.path() << "\n";
    for (const std::string& kv : s.preset.overrides()) f.stream() << "# --set " << kv << "\n";
    f.stream() << s.preset.text();
    f.commit();
  }
  // pipeline.json: a new folder's resolved preset, or an existing one widened by this preset's methods
  const fs::path resolved = s.out / "pipeline.json";
  json doc = widened;
  if (!fs::exists(resolved)) {
    doc = resolved_doc(s.preset, s.jobs);
    doc["preset"] = s.preset.path();
    doc["set"] = s.preset.overrides();
  }
  if (!doc.is_null()) {
    AtomicFile f(resolved.string(), true);
    f.stream() << doc.dump(2) << "\n";
    f.commit();
  }

  int selected = 0;
  double selected_samples = 0;
  for (const RunJob& j : s.jobs)
    if (j.selected) ++selected, selected_samples += j.cfg.total_samples();
  const std::string runs = selected == static_cast<int>(s.jobs.size())
                               ? std::to_string(selected) + " runs"
                               : std::to_string(selected) + " of " + std::to_string(s.jobs.size()) + " runs";
  std::printf("pipeline %s: %s, %.3g env samples in all, %s, out %s\n", s.preset.path().c_str(), runs.c_str(),
              selected_samples, workers.c_str(), s.opt.out_dir.c_str());
  std::fflush(stdout);
}

PipelineReport PipelineSession::finish() {
  Impl& s = *impl_;
  int selected = static_cast<int>(s.queue.size());

  PipelineReport rep;
  rep.selected = selected;
  for (const RunJob& j : s.jobs) rep.trained += j.trained ? 1 : 0;
  int done = 0;
  for (const RunJob& j : s.jobs) done += finished(j) ? 1 : 0;
  rep.complete = done == static_cast<int>(s.jobs.size());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - s.t0).count();
  if (rep.complete && (rep.trained > 0 || !fs::exists(s.out / "summary.json"))) {
    rep.summary_path = write_summary(s.jobs, s.preset, s.out, s.opt, wall);
    std::printf("pipeline done in %.0f s: %s\n", wall, rep.summary_path.c_str());
  } else if (rep.complete) {
    rep.summary_path = (s.out / "summary.json").string();
    std::printf("pipeline: every run was finished already; %s kept\n", rep.summary_path.c_str());
  } else {
    std::printf(
        "pipeline: %d of %zu runs finished in %s; summary.json is written once all are (run the rest with "
        "--only / --shard here, or gather the other machines' run folders here and run again)\n",
        done, s.jobs.size(), s.opt.out_dir.c_str());
  }
  std::fflush(stdout);
  for (const RunJob& j : s.jobs) {
    rep.runs.push_back({j.name, j.dir, j.method, j.target, j.seed, j.selector, finished(j)});
    if (j.selected && !finished(j) && (s.opt.stop_after_s > 0 || stop_requested())) rep.stopped = true;
  }
  if (rep.stopped) {
    if (stop_requested())
      std::printf("pipeline: stopped on an interrupt; continue with --resume (and the same --only / --shard)\n");
    else
      std::printf(
          "pipeline: stopped at the time limit (--stop-after %g s); continue with --resume (and the same "
          "--only / --shard)\n",
          s.opt.stop_after_s);
    std::fflush(stdout);
  }
  return rep;
}

PipelineReport run_pipeline(const PipelineOptions& opt) {
  PipelineSession session(opt);
  const int workers = session.workers();
  session.prepare(std::to_string(workers) + " parallel jobs");
  std::vector<double> samples;
  for (const PipelineSession::Job& j : session.jobs()) samples.push_back(session.job_samples(j.name));
  OverallProgress progress(std::move(samples));
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<PoolJob> pool;
  for (std::size_t k = 0; k < session.jobs().size(); ++k) {
    const PipelineSession::Job& j = session.jobs()[k];
    pool.push_back(
        {j.name,
         j.deps,
         [&session, &progress, k, t0, name = j.name] {
           const bool reused = session.run_job(name);
           session.job_done(name, !reused);
           if (!session.job_finished(name)) return;  // stopped at the time limit (it said so)
           const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
           std::printf("[pipeline] %s\n", progress.done(static_cast<int>(k), name, !reused, elapsed).c_str());
           std::fflush(stdout);
         },
         {},
         session.job_stopped(j.name) ? 1 : 0});  // a stopped run goes on before new ones start
  }
  run_job_pool(pool, workers, "run");
  return session.finish();
}

}  // namespace ir2l::rl
