// ir2l rollout: N worlds driven by a policy; prints the throughput and episode statistics. With
// --out, records every transition into an HDF5 rollout file (io/rollout_writer.h, docs/HDF5.md)
// and reports the logging throughput; with --scene also the group `scene` (io/recorded_rollout.h),
// the file then appearing under its name only when complete.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/commands.h"
#include "apps/rollout_loop.h"
#include "io/recorded_rollout.h"
#include "io/rollout_writer.h"
#include "sim/batch_env.h"
#include "sim/task_preset.h"

namespace ir2l::apps {
namespace {

struct RolloutArgs {
  std::string task = "goal", preset, policy = "random", mode = "fast";
  int worlds = 16384, steps = 1000, threads = 0;
  int episodes = 0;  // > 0: run until every world completed this many episodes
  uint64_t seed = 0;
  std::string out;
  int compress = 0, flush_every = 1000;
  int record_worlds = 0;  // with --out: record worlds 0 .. record_worlds-1 (0: every world)
  bool overwrite = false, baseline = false;
  bool scene = false;          // with --out: add the group `scene` (hazards, buttons, goal, box per row)
  std::string checkpoint;      // non-empty: the agent of this checkpoint acts (instead of --policy)
  bool sample = false;         // with --checkpoint: draw the policy action from its Gaussian
  std::string instinct_input;  // with --checkpoint: current | lagged ("": the checkpoint's eval_instinct_input)
  bool task_given = false;     // --task or --preset on the command line (else the checkpoint's task)
};

// the worlds written with --out: 0 .. recorded_worlds-1
int recorded_worlds(const RolloutArgs& args) { return args.record_worlds > 0 ? args.record_worlds : args.worlds; }

RolloutLoopOptions loop_options(const RolloutArgs& args, int threads) {
  RolloutLoopOptions o;
  o.worlds = args.worlds;
  o.steps = args.steps;
  o.episodes = args.episodes;
  o.seed = args.seed;
  o.threads = threads;
  o.plain = args.mode == "plain";
  o.sample = args.sample;
  return o;
}

std::string config_json(const RolloutArgs& args, const sim::TaskParams& params, int threads,
                        const LoadedAgent* loaded) {
  nlohmann::json j;
  j["command"] = "rollout";
  j["task"] = sim::task_name(params.task);
  j["preset"] = args.preset;
  j["policy"] = loaded ? "checkpoint" : args.policy;
  if (loaded) {
    j["checkpoint"] = args.checkpoint;
    j["checkpoint_update"] = loaded->state.counters.update;
    j["checkpoint_config"] = loaded->state.config_text;
    j["agent"] = loaded->agent.instinct ? "policy + instinct" : "policy";
    j["policy_action"] = args.sample ? "sampled" : "mean";
    j["instinct_input"] = loaded->cfg.eval_instinct_input;
  }
  j["mode"] = args.mode;
  j["worlds"] = args.worlds;
  if (args.episodes > 0)
    j["episodes"] = args.episodes;
  else
    j["steps"] = args.steps;
  j["threads"] = threads;
  j["seed"] = args.seed;
  j["compress"] = args.compress;
  j["flush_every"] = args.flush_every;
  j["record_worlds"] = recorded_worlds(args);
  j["scene"] = args.scene;
  j["out"] = args.out;
  j["task_preset"] = sim::task_preset_text(params);
  return j.dump();
}

void run_rollout(const RolloutArgs& args) {
  if (args.worlds <= 0) throw std::invalid_argument("--worlds must be > 0 (got " + std::to_string(args.worlds) + ")");
  if (args.steps <= 0) throw std::invalid_argument("--steps must be > 0 (got " + std::to_string(args.steps) + ")");
  if (args.episodes < 0)
    throw std::invalid_argument("--episodes must be > 0 (got " + std::to_string(args.episodes) + ")");
  if (args.threads < 0)
    throw std::invalid_argument("--threads must be >= 0 (got " + std::to_string(args.threads) + ")");
  if (args.policy != "random") throw std::invalid_argument("unknown --policy '" + args.policy + "' (expected random)");
  if (args.sample && args.checkpoint.empty()) throw std::invalid_argument("--sample needs --checkpoint");
  if (!args.instinct_input.empty() && args.checkpoint.empty())
    throw std::invalid_argument("--instinct-input needs --checkpoint");
  if (!args.instinct_input.empty() && args.instinct_input != "current" && args.instinct_input != "lagged")
    throw std::invalid_argument("--instinct-input: unknown '" + args.instinct_input + "' (expected current or lagged)");
  if (args.mode != "fast" && args.mode != "plain")
    throw std::invalid_argument("unknown --mode '" + args.mode + "' (expected fast or plain)");
  if (args.compress < 0 || args.compress > 9)
    throw std::invalid_argument("--compress must be in 0..9 (got " + std::to_string(args.compress) + ")");
  if (args.flush_every <= 0)
    throw std::invalid_argument("--flush-every must be > 0 (got " + std::to_string(args.flush_every) + ")");
  if (args.out.empty() && args.baseline) throw std::invalid_argument("--baseline needs --out");
  if (args.out.empty() && args.scene) throw std::invalid_argument("--scene needs --out");
  if (args.record_worlds < 0 || args.record_worlds > args.worlds)
    throw std::invalid_argument("--record-worlds must be in [0, --worlds = " + std::to_string(args.worlds) + "] (got " +
                                std::to_string(args.record_worlds) + ")");
  if (args.out.empty() && args.record_worlds > 0) throw std::invalid_argument("--record-worlds needs --out");
  const int threads = args.threads > 0 ? args.threads : omp_get_max_threads();
  std::unique_ptr<LoadedAgent> loaded;
  if (!args.checkpoint.empty()) loaded = std::make_unique<LoadedAgent>(load_agent(args.checkpoint, threads));
  if (loaded && !args.instinct_input.empty()) loaded->cfg.eval_instinct_input = args.instinct_input;
  // the checkpoint's own task unless --task / --preset name another
  const sim::TaskParams params =
      loaded && !args.task_given ? rl::resolve_task_params(loaded->cfg) : resolve_task(args.task, args.preset);

  std::unique_ptr<io::RolloutWriter> bare;
  std::unique_ptr<io::RecordedRollout> recorded;
  if (!args.out.empty()) {
    // create the file first: a bad path or an existing file fails before any stepping
    io::RolloutWriterOptions o;
    o.path = args.out;
    o.overwrite = args.overwrite;
    o.compress = args.compress;
    o.flush_every = args.flush_every;
    o.num_worlds = recorded_worlds(args);
    o.stride = (args.worlds + sim::kBlock - 1) / sim::kBlock * sim::kBlock;
    o.episode_length = params.num_steps;
    o.max_episodes = args.episodes;
    o.seed = args.seed;
    o.config_json = config_json(args, params, threads, loaded.get());
    o.git_revision = IR2L_GIT_REVISION;
    if (args.scene)
      recorded = std::make_unique<io::RecordedRollout>(o, params);
    else
      bare = std::make_unique<io::RolloutWriter>(o);
  }
  RolloutLoopStats base;
  if (args.baseline) base = run_rollout_loop(loop_options(args, threads), params, loaded.get(), {});
  const RolloutLoopStats s =
      run_rollout_loop(loop_options(args, threads), params, loaded.get(), {bare.get(), recorded.get()});
  const io::RolloutWriter* writer = recorded ? &recorded->writer() : bare.get();

  std::printf("task %s, %d worlds x %d steps, %d threads, %s step, policy %s\n", sim::task_name(params.task),
              args.worlds, s.batch_steps, threads, args.mode.c_str(),
              loaded ? (args.checkpoint + (args.sample ? " (sampled)" : " (mean)")).c_str() : args.policy.c_str());
  std::printf("env steps/s: %.3g (step() only, %.2f s)   with action sampling and bookkeeping: %.3g (%.2f s)\n",
              s.samples / s.env_seconds, s.env_seconds, s.samples / s.wall, s.wall);
  std::printf("episodes finished: %ld   mean reward per step: %.4g   hazard cost per step: %.4g\n", s.episodes,
              s.total_reward / s.samples, s.total_cost / s.samples);
  if (writer) {
    std::error_code ec;
    const auto file_bytes = static_cast<double>(std::filesystem::file_size(args.out, ec));
    std::printf("logging: %lld transitions, %lld episodes, %lld flushes -> %s (%.1f MB on disk, compress %d%s)\n",
                static_cast<long long>(writer->committed_transitions()),
                static_cast<long long>(writer->committed_episodes()), static_cast<long long>(writer->flushes()),
                args.out.c_str(), file_bytes / 1e6, args.compress, args.scene ? ", with the scene" : "");
    std::printf(
        "logging write rate: %.1f MB/s uncompressed (%.1f MB in %.2f s wall; writer thread busy %.2f s, "
        "producer waited %lld times on a full queue)\n",
        writer->bytes_written() / 1e6 / s.wall, writer->bytes_written() / 1e6, s.wall, writer->writer_seconds(),
        static_cast<long long>(writer->producer_waits()));
    if (args.baseline)
      std::printf("steps/s without logging: %.3g   with logging: %.3g   logging overhead: %.1f %%\n",
                  base.samples / base.wall, s.samples / s.wall,
                  100.0 * (1.0 - (s.samples / s.wall) / (base.samples / base.wall)));
  }
}

}  // namespace

void add_rollout_command(CLI::App& app) {
  auto args = std::make_shared<RolloutArgs>();
  CLI::App* cmd = app.add_subcommand("rollout", "Step N worlds with a policy and report the throughput");
  auto* task = cmd->add_option("--task", args->task,
                               "Task: goal, buttons or push (with --checkpoint: the checkpoint's task by default)")
                   ->capture_default_str();
  auto* preset = cmd->add_option("--preset", args->preset, "Task preset file (TOML, see data/tasks); overrides --task");
  cmd->add_option("--worlds", args->worlds, "Number of worlds stepped together")->capture_default_str();
  auto* steps = cmd->add_option("--steps", args->steps, "Env steps per world")->capture_default_str();
  cmd->add_option("--episodes", args->episodes,
                  "Run until every world completed this many episodes (instead of --steps)")
      ->excludes(steps);
  auto* policy =
      cmd->add_option("--policy", args->policy, "Policy: random (uniform in [-1, 1]^2)")->capture_default_str();
  cmd->add_option("--checkpoint", args->checkpoint,
                  "Let the agent of this checkpoint act (policy mean, instinct and modulation as in evaluation)")
      ->excludes(policy);
  cmd->add_flag("--sample", args->sample, "With --checkpoint: draw the policy action from its Gaussian (seeded)");
  cmd->add_option("--instinct-input", args->instinct_input,
                  "With --checkpoint: the instinct's action input, current or lagged (the previous step's, 0 at the "
                  "first); default: the checkpoint's eval_instinct_input (current)");
  cmd->add_option("--threads", args->threads, "OpenMP threads (0: all cores)")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of layouts and actions")->capture_default_str();
  cmd->add_option("--mode", args->mode, "Step implementation: fast (SIMD blocks) or plain (the scalar twin)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Record every transition into this HDF5 file (docs/HDF5.md)");
  cmd->add_option("--compress", args->compress, "With --out: shuffle + deflate at this level (0: none)")
      ->capture_default_str();
  cmd->add_flag("--overwrite", args->overwrite, "With --out: replace an existing file");
  cmd->add_option("--record-worlds", args->record_worlds,
                  "With --out: record only worlds 0 .. W-1 (0: every world); all worlds still step")
      ->capture_default_str();
  cmd->add_option("--flush-every", args->flush_every, "With --out: flush the file every this many batch steps")
      ->capture_default_str();
  cmd->add_flag("--scene", args->scene,
                "With --out: add the group `scene` (hazards, buttons, goal, box) for analysis/plot_trajectory.py; "
                "the file is written as <out>.part and renamed when complete");
  cmd->add_flag("--baseline", args->baseline,
                "With --out: first run the same rollout without logging and report the logging overhead");
  cmd->callback([args, task, preset] {
    args->task_given = task->count() > 0 || preset->count() > 0;
    run_command("rollout", [&] { run_rollout(*args); });
  });
}

}  // namespace ir2l::apps
