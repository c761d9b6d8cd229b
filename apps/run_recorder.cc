#include "apps/run_recorder.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/text_file.h"
#include "rl/agent_actor.h"
#include "rl/checkpoint.h"
#include "rl/progress_log.h"
#include "rl/seeding.h"
#include "sim/task_preset.h"

namespace ir2l::apps {
namespace fs = std::filesystem;
namespace {

// progress.csv as a table (the rows ProgressLog kept); throws MetricsError naming the file
io::MetricsTable read_progress_csv(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw io::MetricsError(p.string() + ": cannot read");
  io::MetricsTable t;
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream ss(l);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    return cells;
  };
  if (!std::getline(in, line)) throw io::MetricsError(p.string() + ": no header");
  t.columns = split(line);
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const auto cells = split(line);
    if (cells.size() != t.columns.size())
      throw io::MetricsError(p.string() + ":" + std::to_string(n) + ": " + std::to_string(cells.size()) +
                             " values for " + std::to_string(t.columns.size()) + " columns");
    for (const std::string& c : cells) t.values.push_back(std::strtod(c.c_str(), nullptr));
  }
  return t;
}

// the rows a resumed run keeps: metrics.h5's when it has them all, else progress.csv's
io::MetricsTable kept_rows(const fs::path& dir, int done, const std::vector<std::string>& columns) {
  if (done <= 0) return {};
  const auto want = static_cast<std::size_t>(done);
  try {
    io::MetricsTable t = io::read_metrics((dir / "metrics.h5").string());
    if (t.columns == columns && t.rows() >= want) {
      t.truncate(want);
      return t;
    }
  } catch (const io::MetricsError&) {
  }
  // absent (a run started by an older build), short or unreadable: rebuilt from progress.csv
  io::MetricsTable t = read_progress_csv(dir / "progress.csv");
  if (t.rows() != want)
    throw io::MetricsError((dir / "progress.csv").string() + ": " + std::to_string(t.rows()) + " rows for " +
                           std::to_string(done) + " updates in the checkpoint");
  std::printf("%s: metrics.h5 rebuilt from progress.csv (%d rows)\n", dir.string().c_str(), done);
  return t;
}

float clip_action(float a) { return std::isnan(a) ? 0.0f : std::fmax(-1.0f, std::fmin(1.0f, a)); }

}  // namespace

std::string recorded_rollout_path(const std::string& run_dir, int update) {
  char name[32];
  std::snprintf(name, sizeof name, "update_%04d.h5", update);
  return (fs::path(run_dir) / "rollouts" / name).string();
}

// ---- StepRecorder ----------------------------------------------------------------------------------

StepRecorder::StepRecorder(std::string path, int worlds, std::string config_json, std::string git_revision)
    : path_(std::move(path)), config_json_(std::move(config_json)), git_(std::move(git_revision)), worlds_(worlds) {}

StepRecorder::~StepRecorder() = default;

void StepRecorder::begin(const sim::BatchEnv& env, const float* obs) {
  const int m = worlds_ > 0 && worlds_ < env.num_worlds() ? worlds_ : env.num_worlds();
  nlohmann::json cfg = nlohmann::json::parse(config_json_);
  cfg["recorded_worlds"] = m;
  cfg["env_seed"] = env.seed();
  cfg["task"] = sim::task_name(env.params().task);
  cfg["task_preset"] = sim::task_preset_text(env.params());
  io::RolloutWriterOptions o;
  o.path = path_;
  o.overwrite = true;  // a resumed run records the same update again: the same content
  o.num_worlds = m;
  o.stride = env.stride();
  o.episode_length = env.params().num_steps;
  o.seed = env.seed();
  o.config_json = cfg.dump();
  o.git_revision = git_;
  fs::create_directories(fs::path(path_).parent_path());
  file_ = std::make_unique<io::RecordedRollout>(o, env.params());
  const auto stride = static_cast<std::size_t>(env.stride());
  final_.assign(2 * stride, 0.0f);
  policy_.assign(2 * stride, 0.0f);
  instinct_.assign(2 * stride, 0.0f);
  modulation_.assign(stride, 1.0f);
  file_->begin(obs, env.state());
}

void StepRecorder::step(const rl::RolloutStepView& v) {
  const int N = v.env->num_worlds();
  const auto stride = static_cast<std::size_t>(v.env->stride()), uN = static_cast<std::size_t>(N);
  for (std::size_t j = 0; j < 2; ++j)
    for (std::size_t w = 0; w < uN; ++w) {
      final_[j * stride + w] = clip_action(v.final_actions[j * stride + w]);  // as the env executes it
      policy_[j * stride + w] = v.policy_actions[j * uN + w];
      if (v.instinct_out) instinct_[j * stride + w] = v.instinct_out[j * uN + w];
    }
  if (v.modulation) std::memcpy(modulation_.data(), v.modulation, sizeof(float) * uN);
  io::StepRecord r = io::step_record(*v.out, final_.data(), v.env->state());
  r.policy_actions = policy_.data();
  if (v.instinct_out) {
    r.instinct_actions = instinct_.data();
    r.modulation = modulation_.data();
  }
  file_->record(r, v.env->state());
}

void StepRecorder::end() { file_->finish(); }

// ---- RunRecorder -----------------------------------------------------------------------------------

RunRecorder::RunRecorder(RecordOptions options) : opt_(std::move(options)) {}

RunRecorder::~RunRecorder() = default;

void RunRecorder::start(const std::string& run_dir, int done_updates) {
  dir_ = run_dir;
  const fs::path dir(run_dir);
  config_text_ = read_text_file<std::runtime_error>((dir / "config.toml").string());
  std::error_code ec;
  if (done_updates == 0) fs::remove_all(dir / "rollouts", ec);  // a new run: none of an earlier one
  // the run's progress.csv columns (PPO-Lagrangian adds some; a resumed run keeps those it started
  // with, rl/progress_log.h)
  rl::TrainConfig cfg;
  rl::apply_toml(cfg, config_text_, (dir / "config.toml").string());
  const std::vector<std::string> columns =
      rl::read_progress_header((dir / "progress.csv").string(), cfg.lagrangian_on());
  metrics_ = std::make_unique<io::MetricsWriter>(
      (dir / "metrics.h5").string(), columns, kept_rows(dir, done_updates, columns), config_text_, opt_.git_revision);
}

rl::RolloutObserver* RunRecorder::rollout_observer(int update) {
  rollout_.reset();
  if (opt_.record_every <= 0 || (update - 1) % opt_.record_every != 0) return nullptr;
  const nlohmann::json cfg = {{"command", "train"}, {"source", "training rollout"},
                              {"update", update},   {"policy_action", "sampled (training)"},
                              {"run_dir", dir_},    {"run_config", config_text_}};
  rollout_ = std::make_unique<StepRecorder>(recorded_rollout_path(dir_, update), opt_.record_worlds, cfg.dump(),
                                            opt_.git_revision);
  return rollout_.get();
}

void RunRecorder::update_done(int, const std::vector<double>& row) {
  rollout_.reset();
  metrics_->append(row);
}

// ---- the evaluation episode --------------------------------------------------------------------------

void record_eval_episode(const std::string& run_dir, const std::string& out_path, const std::string& git_revision) {
  const std::string ckpt = (fs::path(run_dir) / "checkpoint.bin").string();
  rl::Agent agent;
  rl::RunState state;
  rl::load_checkpoint(ckpt, agent, state);
  rl::TrainConfig cfg;
  rl::apply_toml(cfg, state.config_text, ckpt + " (stored config)");
  if (!agent.policy) throw std::invalid_argument(ckpt + ": holds no policy network");
  const sim::TaskParams task = rl::resolve_task_params(cfg);
  // the layout of the final evaluation's episode 0 (rl/trainer.cc, rl/evaluate.cc)
  const std::uint64_t seed = rl::derive_seed(cfg.seed, rl::SeedPurpose::final_eval, 0);
  sim::BatchEnv env(task, 1, seed, {1, sim::StepMode::fast});
  const auto stride = static_cast<std::size_t>(env.stride());
  AlignedVector<float> raw(sim::kObsDim * stride), terminal(sim::kObsDim * stride), reward(stride), cost(stride);
  AlignedVector<float> a_final(2 * stride, 0.0f), a_exec(2 * stride, 0.0f), a_p(2 * stride, 0.0f),
      a_i(2 * stride, 0.0f), m(stride, 1.0f);
  std::vector<std::uint8_t> done(stride, 0);
  const sim::StepOutput out{raw.data(), reward.data(), cost.data(), done.data(), terminal.data(), nullptr};
  rl::AgentActor actor(agent, cfg, 1);
  const rl::AgentActions acts{a_final.data(), a_p.data(), a_i.data(), m.data(), static_cast<int>(stride)};

  const nlohmann::json meta = {{"command", "pipeline"},
                               {"source", "final evaluation, episode 0"},
                               {"checkpoint", ckpt},
                               {"checkpoint_update", state.counters.update},
                               {"policy_action", "mean"},
                               {"recorded_worlds", 1},
                               {"env_seed", seed},
                               {"task", sim::task_name(task.task)},
                               {"task_preset", sim::task_preset_text(task)},
                               {"run_config", state.config_text}};
  io::RolloutWriterOptions o;
  o.path = out_path;
  o.overwrite = true;
  o.num_worlds = 1;
  o.stride = env.stride();
  o.episode_length = task.num_steps;
  o.max_episodes = 1;
  o.seed = seed;
  o.config_json = meta.dump();
  o.git_revision = git_revision;
  io::RecordedRollout file(o, task);
  env.reset(raw.data());
  file.begin(raw.data(), env.state());
  while (!file.episodes_done()) {
    actor.act(raw.data(), static_cast<int>(stride), nullptr, acts);
    for (std::size_t j = 0; j < 2; ++j) a_exec[j * stride] = clip_action(a_final[j * stride]);
    env.step(a_final.data(), out);
    io::StepRecord r = io::step_record(out, a_exec.data(), env.state());
    r.policy_actions = a_p.data();
    if (agent.instinct) {
      r.instinct_actions = a_i.data();
      r.modulation = m.data();
    }
    file.record(r, env.state());
  }
  file.finish();
}

}  // namespace ir2l::apps
