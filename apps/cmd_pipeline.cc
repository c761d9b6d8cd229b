// ir2l pipeline: the whole experiment of a preset (rl/pipeline.h); writes DIR/summary.json, each
// run's metrics.h5 (apps/run_recorder.h), one evaluation episode of each target's first IR2L seed
// (eval_episode.h5, Figure 8) and the figures in DIR/plots/ (apps/pipeline_plots.h).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "apps/pipeline_plots.h"
#include "apps/run_recorder.h"
#include "rl/pipeline.h"
#if IR2L_HAVE_MPI
#include "apps/sweep_mpi.h"
#endif

namespace ir2l::apps {
namespace {

struct PipelineArgs {
  rl::PipelineOptions opt;
  std::string stop_after;  // "" none
  int record_every = 0, record_worlds = 0;
  bool plots = true;
  bool mpi = false;
};

void run(PipelineArgs& a) {
  if (a.record_every < 0)
    throw std::invalid_argument("--record-every must be >= 0 (got " + std::to_string(a.record_every) + ")");
  if (a.record_worlds < 0)
    throw std::invalid_argument("--record-worlds must be >= 0 (got " + std::to_string(a.record_worlds) + ")");
  a.opt.git_revision = IR2L_GIT_REVISION;
  if (!a.stop_after.empty()) a.opt.stop_after_s = parse_duration("--stop-after", a.stop_after);
  const RecordOptions rec{a.record_every, a.record_worlds, IR2L_GIT_REVISION};
  a.opt.observer_factory = [rec](const std::string&) { return std::make_unique<RunRecorder>(rec); };
  // under mpirun the ranks keep the default action: mpirun ends them with SIGTERM when one fails
  if (!a.mpi) stop_on_interrupt();
  rl::PipelineReport rep;
  if (a.mpi) {
#if IR2L_HAVE_MPI
    if (!run_pipeline_mpi(a.opt, &rep)) return;  // ranks other than 0: done
#else
    throw std::invalid_argument(
        "--mpi: this ir2l was built without MPI (install libopenmpi-dev, reconfigure with -DIR2L_MPI=ON)");
#endif
  } else {
    rep = rl::run_pipeline(a.opt);
  }
  if (rep.stopped) std::exit(kExitStopped);
  if (!rep.complete) return;  // the figures need every run
  // Figure 8: the first IR2L seed of each target (after training: no run's result depends on it)
  std::vector<std::string> targets;
  bool recorded = false;
  for (const rl::PipelineRun& r : rep.runs) {
    if (r.method != "ir2l" || std::find(targets.begin(), targets.end(), r.target) != targets.end()) continue;
    targets.push_back(r.target);
    const std::string path = (std::filesystem::path(r.dir) / "eval_episode.h5").string();
    if (std::filesystem::exists(path)) continue;  // deterministic: a resumed pipeline keeps it
    record_eval_episode(r.dir, path, IR2L_GIT_REVISION);
    recorded = true;
    std::printf("[%s] evaluation episode recorded: %s\n", r.name.c_str(), path.c_str());
  }
  // a folder whose every run was finished before keeps its figures
  const bool have_plots = std::filesystem::exists(std::filesystem::path(a.opt.out_dir) / "plots");
  if (a.plots && (rep.trained > 0 || recorded || !have_plots)) write_pipeline_plots(a.opt.out_dir);
}

}  // namespace

void add_pipeline_command(CLI::App& app) {
  auto args = std::make_shared<PipelineArgs>();
  rl::PipelineOptions* opt = &args->opt;
  CLI::App* cmd = app.add_subcommand(
      "pipeline",
      "Run the whole experiment of a preset: Phase 1, Phase 2, the pre-trained baseline's pretraining, "
      "then IR2L, random and pre-trained transfer to Buttons and Push; writes DIR/summary.json (with the "
      "statistics of IR2L against each baseline) and DIR/plots/. In stages: --only phase1 / phase2 / pretrain / "
      "transfer[:METHOD[:TARGET[:SEED]]] and --shard k/n over the transfer runs, on one machine or several "
      "(gather the run folders into one --out and run again for the summary)");
  cmd->add_option("--preset", opt->preset, "Preset name (data/experiments/NAME.toml: paper, small, tiny) or file")
      ->required();
  cmd->add_option("--out", opt->out_dir, "Output folder (one run folder per stage, method, target and seed)")
      ->required();
  cmd->add_option("--set", opt->sets,
                  "Override a preset key: SECTION.KEY=VALUE as if [SECTION] of the preset said KEY = VALUE "
                  "(SECTION: pipeline, common, phase1, phase2, pretrain, transfer, buttons, push; none: common), "
                  "e.g. --set phase2.instinct.hazard_punishment=30 --set pipeline.seeds=[1,2] (repeatable)");
  cmd->add_option("--jobs", opt->jobs,
                  "Runs in parallel (0: the preset's pipeline.jobs, else --threads / threads per run)");
  cmd->add_option("--threads", opt->threads, "Cores to use in all, jobs x each run's `threads` (0: all cores)");
  cmd->add_option("--only", opt->only,
                  "Run only these stages (repeatable or comma-separated): " + rl::pipeline_selectors_help() +
                      ". A stage they start from must be finished in --out (its final_eval.json, config.toml and "
                      "best.bin / checkpoint.bin, e.g. copied from another machine)");
  cmd->add_option("--shard", opt->shard,
                  "k/n: only the k-th of n slices of the transfer runs (of --only's selection; 1-based): one "
                  "slice per machine, then gather the run folders into one --out and run again for summary.json");
  cmd->add_flag("--overwrite", opt->overwrite,
                "Replace an existing pipeline folder; with --only / --shard: redo the selected runs only");
  cmd->add_flag("--resume", opt->resume,
                "Continue an interrupted pipeline of the same experiment (same resolved configuration; jobs and "
                "threads may differ): finished runs are reused, others resumed");
  cmd->add_option(
      "--stop-after", args->stop_after,
      "Time limit of this invocation (e.g. 2.5h, 90m, 2h10m, 3600s): past it no run starts, and running runs "
      "stop after their current update with a checkpoint (exit code 3); --resume continues the folder "
      "with the results of an uninterrupted pipeline (one piece per batch job or machine, docs/TRAINING.md)");
  cmd->add_option("--record-every", args->record_every,
                  "Record the training rollout of updates 1, K+1, ... of every run (rollouts/update_NNNN.h5; 0: none)")
      ->capture_default_str();
  cmd->add_option("--record-worlds", args->record_worlds, "Worlds recorded per rollout (0: all)")
      ->capture_default_str();
  cmd->add_flag("!--no-plots", args->plots, "Do not draw DIR/plots/*.png at the end");
  cmd->add_flag("--mpi", args->mpi,
                "Run the selected runs as an MPI work queue under mpirun/srun (rank 0 hands them out, each run "
                "after the ones it starts from; the queue of ir2l sweep --mpi, docs/SWEEPS.md)");
  cmd->callback([args] { run_command("pipeline", [&] { run(*args); }); });
}

}  // namespace ir2l::apps
