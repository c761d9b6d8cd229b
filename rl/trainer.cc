#include "rl/trainer.h"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/dir_lock.h"
#include "kernels/simd.h"
#include "rl/checkpoint.h"
#include "rl/composition.h"
#include "rl/overall_progress.h"
#include "rl/ppo_update.h"
#include "rl/progress_log.h"
#include "rl/rollout.h"
#include "rl/seeding.h"
#include "rl/stop_request.h"

namespace ir2l::rl {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

TowerShape shape_of(const TrainConfig& c, int input, int output) {
  return TowerShape{input, output, c.network.hidden_layers, c.network.hidden_width};
}

std::string shape_text(const TowerShape& s) {
  return std::to_string(s.input) + "->" + std::to_string(s.hidden_layers) + "x" + std::to_string(s.hidden_width) +
         "->" + std::to_string(s.output);
}

Agent load_agent(const std::string& path) {
  Agent a;
  RunState s;
  load_checkpoint(path, a, s);
  return a;
}

void write_text(const std::string& path, const std::string& text) {
  AtomicFile f(path, true);
  f.stream() << text;
  f.commit();
}

bool looks_like_run(const fs::path& d) {
  for (const char* f : {"config.toml", "checkpoint.bin", "progress.csv", "run.json"})
    if (fs::exists(d / f)) return true;
  return false;
}

// the config a resumed run must match (updates may grow)
void check_resume_config(const TrainConfig& cfg, const std::string& stored, const std::string& file) {
  TrainConfig a;
  apply_toml(a, stored, file);
  // updates may grow; thread counts do not change what a run computes; the frozen networks come
  // from the checkpoint, so where their files were read at the start (policy_checkpoint,
  // instinct_checkpoint) does not matter: a stopped run's folder may move to another machine
  std::string there, here;
  const std::string key = first_config_difference(
      a, cfg, {"updates", "threads", "rollout_threads", "policy_checkpoint", "instinct_checkpoint"}, &there, &here);
  if (!key.empty())
    throw ConfigError(file + ": the checkpoint's config differs from this one: key '" + key + "' is " + there +
                      " there, " + here + " here (resume needs the same config)");
}

struct UpdateRecord {
  RolloutStats roll;
  UpdateStats upd;
  double t_roll = 0, t_upd = 0;
  double lambda = 0, mean_episode_cost = 0;  // PPO-Lagrangian
};

// the optimizer state of a new run: the trained net's Adam moments, PPO-Lagrangian's cost critic and lambda
void start_optimizer(const TrainConfig& cfg, Agent& agent, RunState& state) {
  state.adam.reset(trained_net(agent, cfg));
  if (agent.cost_critic) {
    state.adam.reset_cost(*agent.cost_critic);
    state.lagrange = lagrange_start(cfg.lagrangian);
  }
}

UpdateRecord run_update(const TrainConfig& cfg, const sim::TaskParams& task, Agent& agent, RunState& state,
                        RolloutBuffer& buf, PpoUpdater& ppo, TrainObserver* observer = nullptr) {
  UpdateRecord r;
  const int u = state.counters.update;
  auto t0 = Clock::now();
  r.roll = collect_rollout(cfg, task, agent, u, buf, observer ? observer->rollout_observer(u + 1) : nullptr);
  r.t_roll = seconds_since(t0);
  t0 = Clock::now();
  CostTerms cost;
  if (cfg.lagrangian_on()) {
    // lambda first (OmniSafe PPOLag): from the rollout's finished episodes; kept when none finished
    r.mean_episode_cost = r.roll.episode_cost / std::max(1, r.roll.episodes);
    if (r.roll.episodes > 0) update_lagrange(state.lagrange, cfg.lagrangian, r.mean_episode_cost);
    r.lambda = state.lagrange.lambda;
    cost = {&*agent.cost_critic, r.lambda};
  }
  try {
    r.upd = ppo.update(cfg.ppo, trained_net(agent, cfg), state.adam, buf,
                       derive_seed(cfg.seed, SeedPurpose::minibatch, static_cast<std::uint64_t>(u)),
                       cfg.lagrangian_on() ? &cost : nullptr);
  } catch (const DivergenceError& e) {
    throw DivergenceError("update " + std::to_string(u + 1) + ": " + e.what());
  }
  r.t_upd = seconds_since(t0);
  state.counters.update += 1;
  state.counters.samples += static_cast<double>(buf.samples());
  state.counters.collisions += r.roll.collisions;
  return r;
}

// a frozen or initial network must have been trained in the precision this run computes in
void require_precision(const ActorCritic& net, kernels::Precision want, const std::string& file) {
  if (net.precision() != want)
    throw ConfigError(std::string("key 'precision': ") + kernels::precision_name(want) + ", but " + file +
                      " was trained in " + kernels::precision_name(net.precision()) +
                      " (train every stage in one precision)");
}

}  // namespace

Agent build_agent(const TrainConfig& cfg) {
  const kernels::Precision precision = tower_precision(cfg);
  Agent a;
  if (!cfg.policy_checkpoint.empty()) {
    Agent src = load_agent(cfg.policy_checkpoint);
    require_precision(*src.policy, precision, cfg.policy_checkpoint);
    const TowerShape s = src.policy->shape();
    if (s.input != sim::kObsDim || s.output != kActionDim)
      throw CheckpointError(cfg.policy_checkpoint + ": policy network " + shape_text(s) + " is not a task policy");
    if (!cfg.trains_instinct() && !(s == shape_of(cfg, sim::kObsDim, kActionDim)))
      throw CheckpointError(cfg.policy_checkpoint + ": policy network " + shape_text(s) +
                            " differs from the config's " + shape_text(shape_of(cfg, sim::kObsDim, kActionDim)));
    a.policy = std::move(src.policy);
  } else {
    a.policy.emplace(shape_of(cfg, sim::kObsDim, kActionDim), cfg.network.policy_sigma0);
    a.policy->init(derive_seed(cfg.seed, SeedPurpose::init, 0), 0);
    a.policy->set_precision(precision);
  }
  if (cfg.trains_instinct()) {
    a.instinct.emplace(shape_of(cfg, sim::kObsDim + kActionDim, kInstinctOutDim), cfg.network.instinct_sigma0);
    a.instinct->init(derive_seed(cfg.seed, SeedPurpose::init, 0), 1);
    a.instinct->set_precision(precision);
    kernels::Mlp& actor = a.instinct->actor;
    actor.b(actor.num_layers() - 1)[kInstinctOutDim - 1] += cfg.network.instinct_modulation_bias;
  } else if (!cfg.instinct_checkpoint.empty()) {
    Agent src = load_agent(cfg.instinct_checkpoint);
    if (!src.instinct) throw CheckpointError(cfg.instinct_checkpoint + ": holds no instinct network");
    require_precision(*src.instinct, precision, cfg.instinct_checkpoint);
    const TowerShape s = src.instinct->shape();
    if (s.input != sim::kObsDim + kActionDim || s.output != kInstinctOutDim)
      throw CheckpointError(cfg.instinct_checkpoint + ": instinct network " + shape_text(s) +
                            " has the wrong in/out size");
    a.instinct = std::move(src.instinct);
  }
  if (cfg.lagrangian_on()) {
    // V_c: the reward critic's shape, its own init stream (net 2's first)
    a.cost_critic.emplace(value_tower(a.policy->shape()));
    a.cost_critic->init(derive_seed(cfg.seed, SeedPurpose::init, 0), 4);
    a.cost_critic->precision = precision;
  }
  return a;
}

RunCounters train_in_memory(const TrainConfig& cfg, Agent& agent, RunState& state, int updates) {
  omp_set_num_threads(cfg.threads);
  const sim::TaskParams task = resolve_task_params(cfg);
  if (state.adam.m_actor.empty()) start_optimizer(cfg, agent, state);
  RolloutBuffer buf;
  PpoUpdater ppo(cfg.plain());
  for (int k = 0; k < updates; ++k) run_update(cfg, task, agent, state, buf, ppo);
  return state.counters;
}

TrainResult train(TrainConfig cfg, const TrainOptions& opt) {
  validate(cfg);
  const sim::TaskParams task = resolve_task_params(cfg);
  const fs::path dir(opt.out_dir);
  const std::string ckpt = (dir / "checkpoint.bin").string(), best = (dir / "best.bin").string();
  // one process per run folder (a second pipeline, sweep or train on it would write over this one's
  // files): before the folder is read, or for a new one before it is written
  DirLock lock;
  const auto lock_folder = [&] {
    if (!lock.held() && !lock.try_lock(opt.out_dir))
      throw OutputError(opt.out_dir + ": in use: another process is training this run (one at a time)");
  };
  lock_folder();

  // everything is checked before the folder is touched
  Agent agent;
  RunState state;
  if (opt.resume) {
    if (!fs::exists(ckpt)) throw OutputError(ckpt + ": no checkpoint to resume from");
    load_checkpoint(ckpt, agent, state);
    check_resume_config(cfg, state.config_text, ckpt);
    if (state.counters.update > cfg.updates)
      throw ConfigError("key 'updates': the checkpoint already has " + std::to_string(state.counters.update) +
                        " updates");
  } else {
    agent = build_agent(cfg);
    start_optimizer(cfg, agent, state);
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_empty(dir, ec)) {
      if (!opt.overwrite)
        throw OutputError(opt.out_dir + ": exists (pass --overwrite to replace it, --resume to continue)");
      if (!looks_like_run(dir))
        throw OutputError(opt.out_dir + ": exists and is not a run folder; refusing to overwrite");
      for (const char* f : {"config.toml", "run.json", "progress.csv", "checkpoint.bin", "best.bin", "final_eval.json"})
        fs::remove(dir / f, ec);
      // what the observers of apps/ write beside them (docs/HDF5.md): stale after an overwrite
      for (const char* f : {"metrics.h5", "eval_episode.h5", "rollouts"}) fs::remove_all(dir / f, ec);
    }
  }
  state.config_text = to_toml(cfg);
  {
    const ActorCritic& t = trained_net(agent, cfg);
    if (opt.resume && !has_optimizer_state(state))
      throw CheckpointError(ckpt +
                            ": weights only (no optimizer moments): it can start later runs but not resume its own");
    if (state.adam.m_actor.size() != t.actor.params.size() || state.adam.m_critic.size() != t.critic.params.size() ||
        state.adam.v_actor.size() != t.actor.params.size() || state.adam.v_critic.size() != t.critic.params.size())
      throw CheckpointError(ckpt + ": optimizer state does not match the trained network");
    if (cfg.lagrangian_on() != agent.cost_critic.has_value())
      throw CheckpointError(ckpt + (cfg.lagrangian_on() ? ": holds no cost critic (not a ppo_lagrangian run)"
                                                        : ": holds a cost critic, but the config's algorithm is ppo"));
    if (agent.cost_critic && (state.adam.m_cost.size() != agent.cost_critic->params.size() ||
                              state.adam.v_cost.size() != agent.cost_critic->params.size()))
      throw CheckpointError(ckpt + ": optimizer state does not match the cost critic");
  }
  fs::create_directories(dir);
  lock_folder();
  omp_set_num_threads(cfg.threads);
  if (!opt.resume) {
    write_text((dir / "config.toml").string(), state.config_text);
    nlohmann::json run = {
        {"git_revision", opt.git_revision},
        {"threads", cfg.threads},
        {"phase", cfg.phase},
        {"simd", kernels::simd::kIsa},  // the build's vector ISA: FP32 bits depend on it
        {"precision", cfg.precision},
        {"bf16_path", cfg.precision == "bf16" ? kernels::bf16_path_name(kernels::bf16_active_path()) : "none"},
        {"rollout_layout", cfg.rollout_layout},
        {"task", sim::task_name(task.task)},
        {"checkpoint_version", kCheckpointVersion}};
    write_text((dir / "run.json").string(), run.dump(2) + "\n");
  }
  ProgressLog log((dir / "progress.csv").string(), opt.resume ? state.counters.update : -1, cfg.lagrangian_on());
  if (opt.observer) opt.observer->start(opt.out_dir, state.counters.update);

  RolloutBuffer buf;
  PpoUpdater ppo(cfg.plain());
  const std::string label = opt.label.empty() ? cfg.phase : opt.label;
  const double samples_per_update = static_cast<double>(cfg.worlds) * cfg.steps_per_update;
  // the status line's ETA: from the updates of this invocation (a resumed run's earlier pieces may
  // have run on another machine or beside other work)
  const int first_update = state.counters.update;
  const double wall_before = state.counters.wall_s;
  if (opt.resume) {  // the first status line may be minutes away
    std::printf("[%s] resuming after update %d/%d (%s)\n", label.c_str(), first_update, cfg.updates, ckpt.c_str());
    std::fflush(stdout);
  }
  while (state.counters.update < cfg.updates) {
    const auto t0 = Clock::now();
    UpdateRecord r;
    try {
      r = run_update(cfg, task, agent, state, buf, ppo, opt.observer);
    } catch (const DivergenceError& e) {
      throw std::runtime_error(std::string(e.what()) + "; run stopped, last good checkpoint kept: " + ckpt +
                               " (update " + std::to_string(state.counters.update) + ")");
    }
    const int u = state.counters.update;
    const auto te = Clock::now();
    const EvalResult ev = evaluate(cfg, task, agent, cfg.eval_episodes,
                                   derive_seed(cfg.seed, SeedPurpose::eval, static_cast<std::uint64_t>(u)));
    const double t_eval = seconds_since(te), t_total = seconds_since(t0);
    state.counters.wall_s += t_total;
    const bool improved = cfg.eval_episodes > 0 && ev.mean_return() > state.counters.best_eval;
    if (improved) state.counters.best_eval = ev.mean_return();

    const ActorCritic& net = trained_net(agent, cfg);
    double std_mean = 0;
    for (int j = 0; j < net.action_dim(); ++j)
      std_mean += std::exp(static_cast<double>(net.logstd()[j])) / net.action_dim();
    const double eps = std::max(1, r.roll.episodes);
    std::vector<double> row = {static_cast<double>(u),
                               r.roll.episode_return / eps,
                               r.roll.episode_cost / eps,
                               r.roll.episode_length / eps,
                               ev.mean_return(),
                               ev.mean_cost(),
                               ev.mean_goals(),
                               r.roll.collisions,
                               state.counters.collisions,
                               r.roll.goals,
                               r.roll.train_reward / samples_per_update,
                               r.roll.modulation / samples_per_update,
                               r.upd.loss_pi,
                               r.upd.loss_v,
                               r.upd.loss_total,
                               r.upd.entropy,
                               r.upd.approx_kl,
                               r.upd.clip_fraction,
                               r.upd.grad_norm,
                               std_mean,
                               cfg.ppo.lr,
                               r.upd.return_mean,
                               r.upd.value_mean,
                               r.upd.adv_raw_mean,
                               r.t_roll,
                               r.t_upd,
                               t_eval,
                               t_total,
                               samples_per_update / t_total,
                               state.counters.samples};
    if (cfg.lagrangian_on())
      for (double v : {r.lambda, r.mean_episode_cost, r.upd.loss_vc, r.upd.cost_value_mean}) row.push_back(v);
    const std::vector<double> written = log.append(row);
    if (opt.observer) opt.observer->update_done(u, written);
    save_checkpoint(ckpt, agent, state);
    if (improved) save_checkpoint(best, agent, state);
    if (cfg.status_every > 0 && (u % cfg.status_every == 0 || u == cfg.updates)) {
      const double eta = (state.counters.wall_s - wall_before) / std::max(1, u - first_update) * (cfg.updates - u);
      std::printf(
          "[%s] update %d/%d | %.3g samples/s | ETA %s | eval ret %.3g cost %.0f | collisions %.0f (total %.0f)\n",
          label.c_str(), u, cfg.updates, samples_per_update / t_total, format_duration(eta).c_str(), ev.mean_return(),
          ev.mean_cost(), r.roll.collisions, state.counters.collisions);
      std::fflush(stdout);
    }
    const bool interrupted = stop_requested();
    if (u < cfg.updates && (interrupted || Clock::now() >= opt.deadline)) {
      std::printf("[%s] stopped %s after update %d/%d (checkpoint %s)\n", label.c_str(),
                  interrupted ? "on an interrupt" : "at the time limit", u, cfg.updates, ckpt.c_str());
      std::fflush(stdout);
      TrainResult stopped;
      stopped.counters = state.counters;
      stopped.stopped = true;
      return stopped;
    }
  }

  // final evaluation (deterministic given the final checkpoint)
  TrainResult res;
  res.counters = state.counters;
  res.final_eval =
      evaluate(cfg, task, agent, cfg.final_eval_episodes, derive_seed(cfg.seed, SeedPurpose::final_eval, 0));
  nlohmann::json fe = {{"episodes", cfg.final_eval_episodes},
                       {"returns", res.final_eval.returns},
                       {"costs", res.final_eval.costs},
                       {"lengths", res.final_eval.lengths},
                       {"modulation", res.final_eval.modulation},
                       {"goals", res.final_eval.goals},
                       {"mean_return", res.final_eval.mean_return()},
                       {"median_return", quantile(res.final_eval.returns, 0.5)},
                       {"mean_cost", res.final_eval.mean_cost()},
                       {"mean_goals", res.final_eval.mean_goals()},
                       {"training_collisions", state.counters.collisions},
                       {"training_samples", state.counters.samples},
                       {"wall_s", state.counters.wall_s}};
  write_text((dir / "final_eval.json").string(), fe.dump(2) + "\n");
  return res;
}

}  // namespace ir2l::rl
