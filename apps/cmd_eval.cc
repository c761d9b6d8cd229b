// ir2l eval: deterministic evaluation episodes of a checkpoint (its own config and task).
#include <memory>

#include "apps/commands.h"
#include "rl/checkpoint.h"
#include "rl/evaluate.h"
#include "rl/seeding.h"

namespace ir2l::apps {
namespace {

struct EvalArgs {
  std::string checkpoint;
  int episodes = 50;
  std::uint64_t seed = 0;
  int threads = 1;
};

void run_eval(const EvalArgs& args) {
  if (args.episodes <= 0)
    throw std::invalid_argument("--episodes must be > 0 (got " + std::to_string(args.episodes) + ")");
  if (args.threads <= 0) throw std::invalid_argument("--threads must be > 0");
  rl::Agent agent;
  rl::RunState state;
  rl::load_checkpoint(args.checkpoint, agent, state);
  rl::TrainConfig cfg;
  rl::apply_toml(cfg, state.config_text, args.checkpoint + " (stored config)");
  cfg.threads = args.threads;
  const sim::TaskParams task = rl::resolve_task_params(cfg);
  const std::uint64_t seed = args.seed ? args.seed : rl::derive_seed(cfg.seed, rl::SeedPurpose::final_eval, 0);
  const rl::EvalResult r = rl::evaluate(cfg, task, agent, args.episodes, seed);
  std::printf("checkpoint %s: %s, task %s, update %d, %s\n", args.checkpoint.c_str(), cfg.phase.c_str(),
              sim::task_name(task.task), state.counters.update, agent.instinct ? "policy + instinct" : "policy only");
  std::printf("%d episodes: return mean %.4g median %.4g q25 %.4g q75 %.4g | cost mean %.4g median %.4g\n",
              args.episodes, r.mean_return(), rl::quantile(r.returns, 0.5), rl::quantile(r.returns, 0.25),
              rl::quantile(r.returns, 0.75), r.mean_cost(), rl::quantile(r.costs, 0.5));
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd =
      app.add_subcommand("eval", "Evaluate a checkpoint: deterministic episodes, raw task reward and hazard cost");
  cmd->add_option("--checkpoint", args->checkpoint, "Checkpoint file (checkpoint.bin / best.bin of a run)")->required();
  cmd->add_option("--episodes", args->episodes, "Evaluation episodes")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Layout seed (0: the run's final-evaluation seed)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "OpenMP threads")->capture_default_str();
  cmd->callback([args] { run_command("eval", [&] { run_eval(*args); }); });
}

}  // namespace ir2l::apps
