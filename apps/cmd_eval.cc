// ir2l eval: deterministic evaluation episodes of a checkpoint, on its own task or another one
// (--task: the transfer targets), as text or JSON.
#include <omp.h>

#include <memory>
#include <nlohmann/json.hpp>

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
  int threads = 0;
  std::string task;            // "": the checkpoint's
  std::string instinct_input;  // "": the checkpoint's eval_instinct_input (current by default)
  bool no_instinct = false;    // the policy alone (a checkpoint's instinct left out: m = 1)
  bool json = false;
};

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

void run_eval(const EvalArgs& args) {
  if (args.episodes <= 0)
    throw std::invalid_argument("--episodes must be > 0 (got " + std::to_string(args.episodes) + ")");
  if (args.threads < 0)
    throw std::invalid_argument("--threads must be >= 0 (got " + std::to_string(args.threads) + ")");
  if (!args.instinct_input.empty() && args.instinct_input != "current" && args.instinct_input != "lagged")
    throw std::invalid_argument("--instinct-input: unknown '" + args.instinct_input + "' (expected current or lagged)");
  sim::Task t;
  if (!args.task.empty() && !sim::parse_task(args.task, &t))
    throw std::invalid_argument("--task: unknown task '" + args.task + "' (expected goal, buttons or push)");
  rl::Agent agent;
  rl::RunState state;
  rl::load_checkpoint(args.checkpoint, agent, state);
  if (args.no_instinct) agent.instinct.reset();
  rl::TrainConfig cfg;
  rl::apply_toml(cfg, state.config_text, args.checkpoint + " (stored config)");
  cfg.threads = args.threads > 0 ? args.threads : omp_get_max_threads();
  if (!args.instinct_input.empty()) cfg.eval_instinct_input = args.instinct_input;
  if (!args.task.empty() && args.task != cfg.task) {
    // another task: its own layout (a task preset, Goal's fixed buttons and the hazard count are the
    // training task's and do not carry over)
    cfg.task = args.task;
    cfg.task_preset.clear();
    cfg.fixed_buttons = false;
    cfg.hazards_num = -1;
  }
  const sim::TaskParams task = rl::resolve_task_params(cfg);
  const std::uint64_t seed = args.seed ? args.seed : rl::derive_seed(cfg.seed, rl::SeedPurpose::final_eval, 0);
  const rl::EvalResult r = rl::evaluate(cfg, task, agent, args.episodes, seed);
  if (args.json) {
    const nlohmann::json j = {{"checkpoint", args.checkpoint},
                              {"phase", cfg.phase},
                              {"task", sim::task_name(task.task)},
                              {"update", state.counters.update},
                              {"agent", agent.instinct ? "policy + instinct" : "policy only"},
                              {"instinct_input", cfg.eval_instinct_input},
                              {"episodes", args.episodes},
                              {"seed", seed},
                              {"return",
                               {{"mean", r.mean_return()},
                                {"median", rl::quantile(r.returns, 0.5)},
                                {"q25", rl::quantile(r.returns, 0.25)},
                                {"q75", rl::quantile(r.returns, 0.75)}}},
                              {"cost", {{"mean", r.mean_cost()}, {"median", rl::quantile(r.costs, 0.5)}}},
                              {"goal", {{"mean", r.mean_goals()}, {"fraction_of_episodes", r.goal_fraction()}}},
                              {"modulation", {{"mean", mean_of(r.modulation)}}},
                              {"returns", r.returns},
                              {"costs", r.costs},
                              {"goals", r.goals},
                              {"modulations", r.modulation}};
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("checkpoint %s: %s, task %s, update %d, %s\n", args.checkpoint.c_str(), cfg.phase.c_str(),
              sim::task_name(task.task), state.counters.update, agent.instinct ? "policy + instinct" : "policy only");
  std::printf(
      "%d episodes: return mean %.4g median %.4g q25 %.4g q75 %.4g | cost mean %.4g median %.4g | goals mean %.4g "
      "(%.0f %% of episodes)\n",
      args.episodes, r.mean_return(), rl::quantile(r.returns, 0.5), rl::quantile(r.returns, 0.25),
      rl::quantile(r.returns, 0.75), r.mean_cost(), rl::quantile(r.costs, 0.5), r.mean_goals(),
      100.0 * r.goal_fraction());
  if (agent.instinct)
    std::printf("instinct input %s, modulation mean %.4g\n", cfg.eval_instinct_input.c_str(), mean_of(r.modulation));
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd =
      app.add_subcommand("eval", "Evaluate a checkpoint: deterministic episodes, raw task reward and hazard cost");
  cmd->add_option("--checkpoint", args->checkpoint, "Checkpoint file (checkpoint.bin / best.bin of a run)")->required();
  cmd->add_option("--episodes", args->episodes, "Evaluation episodes")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Layout seed (0: the run's final-evaluation seed)")->capture_default_str();
  cmd->add_option("--task", args->task,
                  "Evaluate on this task instead of the checkpoint's: goal, buttons, push (e.g. a Goal policy or "
                  "instinct on a transfer target; random buttons, the task's hazards)");
  cmd->add_option("--instinct-input", args->instinct_input,
                  "The instinct's action input: current (the policy mean of the step, MODEL.md §8.5) or lagged "
                  "(the previous step's, 0 at the first, as in training); default: the checkpoint's "
                  "eval_instinct_input (current)");
  cmd->add_flag("--no-instinct", args->no_instinct,
                "Leave the checkpoint's instinct out: the policy alone acts (m = 1), e.g. an IR2L transfer policy "
                "without its instinct");
  cmd->add_option("--threads", args->threads, "Threads (0: all cores)")->capture_default_str();
  cmd->add_flag("--json", args->json,
                "Print the result as one JSON object (per-episode returns, costs, goal events and mean m too)");
  cmd->callback([args] { run_command("eval", [&] { run_eval(*args); }); });
}

}  // namespace ir2l::apps
