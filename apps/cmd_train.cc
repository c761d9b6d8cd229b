// ir2l train: one training phase from a config file plus --set overrides (rl/trainer.h); records
// metrics.h5 and, with --record-every, rollout files beside progress.csv (apps/run_recorder.h).
#include <omp.h>

#include <chrono>
#include <memory>
#include <toml++/toml.h>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "apps/run_recorder.h"
#include "common/text_file.h"
#include "rl/trainer.h"

namespace ir2l::apps {
namespace {

struct TrainArgs {
  std::string config, out;
  std::vector<std::string> sets;
  bool resume = false, overwrite = false;
  int record_every = 0, record_worlds = 0;
  int threads = 0;
  std::string stop_after;  // "" none
};

// an experiment preset given as a training config: say which command takes it
bool looks_like_preset(const std::string& text) {
  try {
    const toml::table t = toml::parse(text);
    for (const char* s : {"pipeline", "common", "phase1", "phase2", "pretrain", "transfer"})
      if (t[s].is_table()) return true;
  } catch (const toml::parse_error&) {
  }
  return false;
}

void run_train(const TrainArgs& args) {
  if (args.out.empty()) throw std::invalid_argument("--out is required");
  if (args.threads < 0)
    throw std::invalid_argument("--threads must be >= 0 (got " + std::to_string(args.threads) + ")");
  rl::TrainConfig cfg;
  bool threads_given = false;
  if (!args.config.empty()) {
    const std::string text = read_text_file<std::invalid_argument>(args.config, "cannot read config");
    if (looks_like_preset(text))
      throw std::invalid_argument(args.config +
                                  ": is an experiment preset (ir2l pipeline --preset); ir2l train takes one phase's "
                                  "config, e.g. data/configs/phase1-small.toml");
    rl::apply_toml(cfg, text, args.config);
    threads_given = toml::parse(text)["threads"].is_value();
  }
  for (const auto& s : args.sets) {
    rl::apply_setting(cfg, s);
    threads_given = threads_given || s.rfind("threads=", 0) == 0;
  }
  // threads: --threads, else the config's, else all cores (what a run computes does not depend on it)
  if (args.threads > 0)
    cfg.threads = args.threads;
  else if (!threads_given)
    cfg.threads = omp_get_max_threads();
  if (args.record_every < 0)
    throw std::invalid_argument("--record-every must be >= 0 (got " + std::to_string(args.record_every) + ")");
  if (args.record_worlds < 0 || args.record_worlds > cfg.worlds)
    throw std::invalid_argument("--record-worlds must be in [0, worlds = " + std::to_string(cfg.worlds) + "] (got " +
                                std::to_string(args.record_worlds) + ")");
  RunRecorder recorder({args.record_every, args.record_worlds, IR2L_GIT_REVISION});
  rl::TrainOptions opt;
  opt.observer = &recorder;
  opt.out_dir = args.out;
  opt.resume = args.resume;
  opt.overwrite = args.overwrite;
  opt.git_revision = IR2L_GIT_REVISION;
  if (!args.stop_after.empty())
    opt.deadline = std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(parse_duration("--stop-after", args.stop_after)));
  stop_on_interrupt();
  const rl::TrainResult r = rl::train(cfg, opt);
  if (r.stopped) {
    std::printf("train: continue with --resume (the same --out and config)\n");
    std::exit(kExitStopped);
  }
  std::printf(
      "final evaluation over %zu episodes: mean return %.4g, median %.4g, mean cost %.4g; training collisions %.0f\n",
      r.final_eval.returns.size(), r.final_eval.mean_return(), rl::quantile(r.final_eval.returns, 0.5),
      r.final_eval.mean_cost(), r.counters.collisions);
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* cmd =
      app.add_subcommand("train", "Train one phase (policy or instinct) from a config; writes a run folder");
  cmd->add_option(
      "--config", args->config,
      "Training config (TOML, the keys below; ready ones in data/configs/: phase1-small.toml, phase2-small.toml, "
      "transfer-small.toml; an experiment preset of data/experiments/ is for ir2l pipeline)");
  cmd->add_option("--set", args->sets, "Override one config key: key=value (repeatable)");
  cmd->add_option("--out", args->out,
                  "Run folder (config.toml, progress.csv, metrics.h5, checkpoint.bin, final_eval.json)")
      ->required();
  cmd->add_option("--threads", args->threads, "Threads (0: the config's `threads`, else all cores)")
      ->capture_default_str();
  cmd->add_flag("--resume", args->resume, "Continue the run in --out from its checkpoint (bit-identical results)");
  cmd->add_flag("--overwrite", args->overwrite, "Replace an existing run folder");
  cmd->add_option(
      "--stop-after", args->stop_after,
      "Time limit (e.g. 2.5h, 90m, 2h10m, 3600s): the update that ends past it is the last, with its checkpoint; "
      "the run stops unfinished (exit code 3) and --resume continues it with the same results");
  cmd->add_option("--record-every", args->record_every,
                  "Record the training rollout of updates 1, K+1, 2K+1, ... to rollouts/update_NNNN.h5 (0: none)")
      ->capture_default_str();
  cmd->add_option("--record-worlds", args->record_worlds, "Worlds recorded per rollout (0: all)")
      ->capture_default_str();
  cmd->footer("Config keys (key = default):\n" + rl::describe_keys());
  cmd->callback([args] { run_command("train", [&] { run_train(*args); }); });
}

}  // namespace ir2l::apps
