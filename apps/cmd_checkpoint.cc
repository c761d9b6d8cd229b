// ir2l checkpoint: look into a checkpoint (info) and write its weights-only copy (strip), the form
// in which finished stages are committed and copied between machines (docs/TRAINING.md).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "common/atomic_file.h"
#include "rl/checkpoint.h"
#include "rl/train_config.h"

namespace ir2l::apps {
namespace {

namespace fs = std::filesystem;

struct CheckpointArgs {
  std::string in, out;
  bool overwrite = false;
  bool json = false;
};

double megabytes(std::uintmax_t bytes) { return static_cast<double>(bytes) / 1e6; }

nlohmann::json net_json(const std::optional<rl::ActorCritic>& net) {
  if (!net) return nullptr;
  const rl::TowerShape& s = net->shape();
  return {{"input", s.input},
          {"output", s.output},
          {"hidden_layers", s.hidden_layers},
          {"hidden_width", s.hidden_width},
          {"params", net->actor.params.size() + net->critic.params.size()}};
}

std::string net_text(const std::optional<rl::ActorCritic>& net) {
  if (!net) return "-";
  const rl::TowerShape& s = net->shape();
  return std::to_string(s.hidden_layers) + "x" + std::to_string(s.hidden_width) + " (in " + std::to_string(s.input) +
         ", out " + std::to_string(s.output) + ")";
}

void run_info(const CheckpointArgs& args) {
  rl::Agent agent;
  rl::RunState state;
  rl::load_checkpoint(args.in, agent, state);
  rl::TrainConfig cfg;
  rl::apply_toml(cfg, state.config_text, args.in + " (stored config)");
  const rl::RunCounters& c = state.counters;
  const bool resumable = rl::has_optimizer_state(state);
  const auto bytes = fs::file_size(args.in);
  if (args.json) {
    nlohmann::json j = {{"file", args.in},
                        {"bytes", bytes},
                        {"format_version", rl::kCheckpointVersion},
                        {"phase", cfg.phase},
                        {"task", cfg.task},
                        {"algorithm", cfg.algorithm},
                        {"precision", cfg.precision},
                        {"update", c.update},
                        {"updates", cfg.updates},
                        {"samples", c.samples},
                        {"collisions", c.collisions},
                        {"best_eval", c.update > 0 && cfg.eval_episodes > 0 ? nlohmann::json(c.best_eval) : nullptr},
                        {"wall_s", c.wall_s},
                        {"policy", net_json(agent.policy)},
                        {"instinct", net_json(agent.instinct)},
                        {"cost_critic", agent.cost_critic.has_value()},
                        {"optimizer_state", resumable},
                        {"adam_step", state.adam.step}};
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("%s: ir2l checkpoint, format %u, %.1f MB\n", args.in.c_str(), rl::kCheckpointVersion, megabytes(bytes));
  std::printf("run: phase %s, task %s, %s, precision %s\n", cfg.phase.c_str(), cfg.task.c_str(), cfg.algorithm.c_str(),
              cfg.precision.c_str());
  std::printf("progress: update %d of %d, %.4g samples, %.0f training collisions, %.4g s of training\n", c.update,
              cfg.updates, c.samples, c.collisions, c.wall_s);
  if (c.update > 0 && cfg.eval_episodes > 0) std::printf("best evaluation return: %.4g\n", c.best_eval);
  std::printf("networks: policy %s, instinct %s, cost critic %s\n", net_text(agent.policy).c_str(),
              net_text(agent.instinct).c_str(), agent.cost_critic ? "yes" : "-");
  if (resumable)
    std::printf("optimizer: Adam moments at step %lld (the run can be resumed)\n",
                static_cast<long long>(state.adam.step));
  else
    std::printf("optimizer: none, weights only (starts later runs; cannot resume its own)\n");
}

void run_strip(const CheckpointArgs& args) {
  std::error_code ec;  // with --overwrite the output may be the input: the write is atomic
  if (!args.overwrite && fs::exists(args.out, ec))
    throw OutputError(args.out + ": exists (pass --overwrite to replace it)");
  rl::Agent agent;
  rl::RunState state;
  rl::load_checkpoint(args.in, agent, state);
  const auto before = fs::file_size(args.in);
  rl::strip_optimizer(state);
  rl::save_checkpoint(args.out, agent, state);
  std::printf("wrote %s: weights only, %.1f MB (%s: %.1f MB)\n", args.out.c_str(), megabytes(fs::file_size(args.out)),
              args.in.c_str(), megabytes(before));
}

}  // namespace

void add_checkpoint_command(CLI::App& app) {
  auto args = std::make_shared<CheckpointArgs>();
  CLI::App* cmd = app.add_subcommand("checkpoint", "Inspect a checkpoint, or write its weights-only copy");
  cmd->require_subcommand(1);

  CLI::App* info = cmd->add_subcommand(
      "info", "What a checkpoint holds: phase, task, precision, progress, networks, whether it can resume");
  info->add_option("file", args->in, "Checkpoint file (checkpoint.bin / best.bin of a run)")
      ->required()
      ->check(CLI::ExistingFile);
  info->add_flag("--json", args->json, "Print one JSON object");
  info->callback([args] { run_command("checkpoint info", [&] { run_info(*args); }); });

  CLI::App* strip = cmd->add_subcommand(
      "strip",
      "Write a copy without the optimizer's moments (about a third of the size): it starts later runs (a frozen "
      "policy or instinct, a pre-trained policy) but cannot resume its own run; the form in which finished "
      "pipeline stages are committed (docs/TRAINING.md)");
  strip->add_option("input", args->in, "Checkpoint to read")->required()->check(CLI::ExistingFile);
  strip->add_option("output", args->out, "Weights-only checkpoint to write (atomically)")->required();
  strip->add_flag("--overwrite", args->overwrite, "Replace an existing output file (may be the input itself)");
  strip->callback([args] { run_command("checkpoint strip", [&] { run_strip(*args); }); });
  for (CLI::App* sub : {info, strip}) sub->footer(kExitCodes);  // main() adds it to the first level only
}

}  // namespace ir2l::apps
