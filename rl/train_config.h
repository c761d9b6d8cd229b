// Every setting of one training phase in one struct, defaults from MODEL.md §4–§8 (the authors' code, §10).
// Keys are named as in the TOML config: top-level run keys (`seed`, `worlds`, ...) and the
// sections `network.*`, `ppo.*`, `normalize.*`, `instinct.*`. config_keys() lists them all with
// range, meaning and MODEL.md source; it drives parsing, --set, validation, --help and the resolved
// config written into run folders.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "kernels/bf16.h"
#include "rl/rewards.h"
#include "sim/task_params.h"

namespace ir2l::rl {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct NetworkConfig {
  int hidden_layers = 3;  // MODEL.md §4: 3×512 Tanh
  int hidden_width = 512;
  float policy_sigma0 = 0.6f;    // MODEL.md §4 table
  float instinct_sigma0 = 0.7f;  // MODEL.md §10 #3
  // added to the PyTorch-default initial bias of the instinct's m_raw output (Phase 2 only): the
  // initial mean modulation is then about (tanh(bias) + 1) / 2. 0 = MODEL.md §4's init; a DEVIATION
  // otherwise (docs/TRAINING.md, "Where the instinct starts")
  float instinct_modulation_bias = 0.0f;
};

struct PpoHyper {
  int epochs = 4;  // MODEL.md §7
  int minibatches = 1;
  float clip = 0.2f;
  bool clipped_value = true;
  float value_coef = 0.5f;
  float entropy_coef = 0.01f;
  float lr = 1e-3f;
  float adam_eps = 1e-5f;
  float max_grad_norm = 0.5f;
  float gamma = 0.99f;
  bool use_gae = false;
  float gae_lambda = 0.95f;
  int chunk = 8192;  // samples per forward/backward pass (memory only; same gradient)
};

struct NormalizeConfig {
  bool obs = true;     // MODEL.md §2 VecNormalize
  bool reward = true;  // MODEL.md §6
  float obs_clip = 10.0f;
  float reward_clip = 10.0f;
};

struct InstinctConfig {
  std::string reward_form = "code";  // "code" | "paper" (MODEL.md §6, §10 #2)
  InstinctRewardParams reward;
  bool lagged_action = true;            // MODEL.md §10 #6: previous step's policy action in training
  bool clip_modulation = false;         // MODEL.md §10 #7
  bool deterministic_policy = false;    // MODEL.md §10 #4 (Phase 2)
  bool deterministic_instinct = false;  // MODEL.md §10 #5 (transfer)
};

// PPO-Lagrangian (OmniSafe's PPOLag, docs/TRAINING.md "PPO-Lagrangian"): the hazard indicator h is a
// cost with its own critic; lambda >= 0 is trained by Adam on -lambda (J_c - cost_limit) once per update
struct LagrangianConfig {
  float cost_limit = 25.0f;    // episode cost limit d (Safety-Gymnasium's usual 25 for 1000 steps)
  float lambda_init = 0.001f;  // OmniSafe's lagrangian_multiplier_init
  float lambda_lr = 0.035f;    // OmniSafe's lambda_lr (Adam)
  float lambda_max = -1.0f;    // upper clamp of lambda; -1: none
};

struct TrainConfig {
  // "ppo": PPO on the reward; "ppo_lagrangian": PPO-Lagrangian with the hazard indicator as a cost
  std::string algorithm = "ppo";
  std::string phase = "policy";  // "policy": train the task policy; "instinct": Phase 2
  std::string task = "goal";     // goal | buttons | push
  std::string task_preset;       // TOML task preset (data/tasks); overrides `task`
  bool fixed_buttons = true;     // Task Goal: buttons at (±1.5, ±1.5) (Phase 1/2) or random (HEAD)
  int hazards_num = -1;          // -1: the task's
  int episode_steps = -1;        // -1: the task's num_steps (1000)
  std::uint64_t seed = 1;
  int worlds = 24;              // MODEL.md §7 NUM_PROC
  int steps_per_update = 9000;  // per world
  int updates = 300;
  int threads = 1;
  // threads of the rollout's step-by-step inference: 0 (auto) = `threads` above 64 worlds, the calling
  // thread up to 64 (robust on a shared machine); k > 0: k threads at any size (whole towers per
  // thread at small batches: faster on idle cores, slower when other processes compete for them)
  int rollout_threads = 0;
  std::string implementation = "fast";  // "plain": the kernels' and the env step's plain twins
  bool plain() const { return implementation == "plain"; }
  // the towers' arithmetic: "fp32", or "bf16" (BF16 GEMM inputs, FP32 accumulation, kernels/bf16.h)
  std::string precision = "fp32";
  // how one update's worlds x steps_per_update samples are collected: "paper" = `worlds` workers
  // stepping steps_per_update steps (episodes back to back); "wide" = worlds x (steps_per_update /
  // episode length) workers for one episode each (the same number of independent episodes, towers on
  // wider batches; the running statistics see the steps in another order: docs/TRAINING.md)
  std::string rollout_layout = "paper";
  bool wide_rollout() const { return rollout_layout == "wide"; }
  float hazard_penalty = 0.0f;      // H_t of r* = r~ − H_t·h
  std::string policy_checkpoint;    // instinct phase: the frozen policy; policy phase: initial weights
  std::string instinct_checkpoint;  // policy phase: the frozen instinct (IR²L transfer)
  int eval_episodes = 1;            // deterministic episodes after every update (MODEL.md §8.5)
  int final_eval_episodes = 50;
  // the instinct's action input in deterministic evaluation (rl/agent_actor.h): "current" = the policy
  // mean of this step (the authors' EvalActorCritic, MODEL.md §8.5); "lagged" = the previous step's
  // policy action, 0 at the first step, as the training rollout composes with instinct.lagged_action
  std::string eval_instinct_input = "current";
  bool eval_lagged_instinct() const { return eval_instinct_input == "lagged"; }
  int status_every = 1;  // status line every k updates (0: none)

  NetworkConfig network;
  PpoHyper ppo;
  NormalizeConfig normalize;
  InstinctConfig instinct;
  LagrangianConfig lagrangian;

  bool lagrangian_on() const { return algorithm == "ppo_lagrangian"; }
  bool trains_instinct() const { return phase == "instinct"; }
  // env samples the run trains on: updates x worlds x steps per update
  double total_samples() const {
    return static_cast<double>(updates) * static_cast<double>(worlds) * static_cast<double>(steps_per_update);
  }
};

struct ConfigKey {
  std::string name;
  std::variant<int*, float*, bool*, std::string*, std::uint64_t*> value;
  double min = 0, max = 0;           // numeric range (inclusive), strings: unchecked
  std::vector<std::string> choices;  // strings: allowed values (empty = any)
  std::string doc;
};

std::vector<ConfigKey> config_keys(TrainConfig& c);

// applies one TOML document / one `key=value` to c; errors name the file or the key
void apply_toml(TrainConfig& c, const std::string& text, const std::string& source);
void apply_setting(TrainConfig& c, const std::string& key_equals_value);
// range checks of every key and cross-key consistency; throws ConfigError naming the key
void validate(TrainConfig& c);
// the resolved config as TOML (every key, in config_keys order)
std::string to_toml(TrainConfig& c);
// key = default, doc lines (for --help)
std::string describe_keys();

// a config's every key as text (config_keys order); for comparing resolved configs
std::vector<std::pair<std::string, std::string>> config_values(const TrainConfig& c);

// the first key whose value differs between two resolved configs, skipping `ignore`; "" if none.
// *a_value / *b_value get the two values.
std::string first_config_difference(const TrainConfig& a, const TrainConfig& b, const std::vector<std::string>& ignore,
                                    std::string* a_value = nullptr, std::string* b_value = nullptr);

// the task this config trains on (task or task_preset, with fixed_buttons, hazards_num, episode_steps)
sim::TaskParams resolve_task_params(const TrainConfig& c);

// the towers' precision of a config (key `precision`)
kernels::Precision tower_precision(const TrainConfig& c);
// the precision a stored config (a checkpoint's) was trained in; "fp32" where the key is absent
kernels::Precision stored_precision(const std::string& config_text, const std::string& source);

// one update's rollout: N workers x T steps (worlds x steps_per_update, or the wide layout)
struct RolloutShape {
  int worlds = 0, steps = 0;
};
RolloutShape rollout_shape(const TrainConfig& c, int episode_steps);

}  // namespace ir2l::rl
