// ir2l train: one training phase from a config file plus --set overrides (rl/trainer.h); records
// metrics.h5 and, with --record-every, rollout files beside progress.csv (apps/run_recorder.h).
#include <memory>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/commands.h"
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
};

void run_train(const TrainArgs& args) {
  if (args.out.empty()) throw std::invalid_argument("--out is required");
  rl::TrainConfig cfg;
  if (!args.config.empty())
    rl::apply_toml(cfg, read_text_file<std::invalid_argument>(args.config, "cannot read config"), args.config);
  for (const auto& s : args.sets) rl::apply_setting(cfg, s);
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
  const rl::TrainResult r = rl::train(cfg, opt);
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
  cmd->add_option("--config", args->config, "Training config (TOML; see docs/TRAINING.md and data/experiments)");
  cmd->add_option("--set", args->sets, "Override one config key: key=value (repeatable)");
  cmd->add_option("--out", args->out,
                  "Run folder (config.toml, progress.csv, metrics.h5, checkpoint.bin, final_eval.json)")
      ->required();
  cmd->add_flag("--resume", args->resume, "Continue the run in --out from its checkpoint (bit-identical results)");
  cmd->add_flag("--overwrite", args->overwrite, "Replace an existing run folder");
  cmd->add_option("--record-every", args->record_every,
                  "Record the training rollout of updates 1, K+1, 2K+1, ... to rollouts/update_NNNN.h5 (0: none)")
      ->capture_default_str();
  cmd->add_option("--record-worlds", args->record_worlds, "Worlds recorded per rollout (0: all)")
      ->capture_default_str();
  cmd->footer("Config keys (key = default):\n" + rl::describe_keys());
  cmd->callback([args] { run_command("train", [&] { run_train(*args); }); });
}

}  // namespace ir2l::apps
