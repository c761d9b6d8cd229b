#include "rl/train_config.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <toml++/toml.h>

#include "sim/task_preset.h"

namespace ir2l::rl {
namespace {

constexpr double kBig = 1e9;

template <class T>
ConfigKey key(std::string name, T* p, double lo, double hi, std::string doc) {
  return ConfigKey{std::move(name), p, lo, hi, {}, std::move(doc)};
}
ConfigKey choice(std::string name, std::string* p, std::vector<std::string> choices, std::string doc) {
  return ConfigKey{std::move(name), p, 0, 0, std::move(choices), std::move(doc)};
}

ConfigKey* find_key(std::vector<ConfigKey>& keys, const std::string& name) {
  for (auto& k : keys)
    if (k.name == name) return &k;
  return nullptr;
}

std::string format_value(const ConfigKey& k, bool toml_quotes) {
  std::ostringstream s;
  std::visit(
      [&](auto* p) {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, bool>)
          s << (*p ? "true" : "false");
        else if constexpr (std::is_same_v<T, std::string>)
          s << (toml_quotes ? "\"" + *p + "\"" : *p);
        else if constexpr (std::is_same_v<T, float>) {
          s.precision(9);
          s << static_cast<double>(*p);
          if (std::floor(*p) == *p && std::abs(*p) < 1e15f) s << ".0";
        } else
          s << *p;
      },
      k.value);
  return s.str();
}

// numbers from TOML or from text
void set_number(ConfigKey& k, double v, bool is_integer, const std::string& where) {
  const std::string name = where + "key '" + k.name + "'";
  std::visit(
      [&](auto* p) {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, std::string>) {
          throw ConfigError(name + ": expected a " + std::string(std::is_same_v<T, bool> ? "boolean" : "string"));
        } else {
          if constexpr (!std::is_same_v<T, float>)
            if (!is_integer) throw ConfigError(name + ": expected an integer");
          if (!std::isfinite(v)) throw ConfigError(name + ": value must be finite");
          bool out = v < k.min || v > k.max;
          // a float key against its bounds as floats: a bound that no float holds exactly (1e-20) is
          // then the float nearest it, which config.toml writes back as 9.99999968e-21
          if constexpr (std::is_same_v<T, float>)
            if (out && std::abs(v) <= std::numeric_limits<float>::max())
              out = static_cast<float>(v) < static_cast<float>(k.min) ||
                    static_cast<float>(v) > static_cast<float>(k.max);
          if (out) {
            std::ostringstream s;
            s.precision(10);  // bounds such as 1048576 whole, not 1.04858e+06
            s << name << ": value " << v << " out of range [" << k.min << ", " << k.max << "]";
            throw ConfigError(s.str());
          }
          *p = static_cast<T>(v);
        }
      },
      k.value);
}

void set_from_node(ConfigKey& k, const toml::node& n, const std::string& where) {
  const std::string name = where + "key '" + k.name + "'";
  if (n.is_integer()) return set_number(k, static_cast<double>(*n.value<int64_t>()), true, where);
  if (n.is_floating_point()) return set_number(k, *n.value<double>(), false, where);
  if (n.is_boolean()) {
    if (auto* b = std::get_if<bool*>(&k.value)) {
      **b = *n.value<bool>();
      return;
    }
    throw ConfigError(name + ": expected a number or string, got a boolean");
  }
  if (n.is_string()) {
    auto* s = std::get_if<std::string*>(&k.value);
    if (!s) throw ConfigError(name + ": expected a number or boolean, got a string");
    const std::string v = *n.value<std::string>();
    if (!k.choices.empty() && std::find(k.choices.begin(), k.choices.end(), v) == k.choices.end())
      throw ConfigError(name + ": unknown value '" + v + "'");
    **s = v;
    return;
  }
  throw ConfigError(name + ": unsupported value type");
}

void apply_table(std::vector<ConfigKey>& keys, const toml::table& t, const std::string& prefix,
                 const std::string& source) {
  for (auto&& [k, v] : t) {
    const std::string name = prefix + std::string(k.str());
    const std::string where = source + ":" + std::to_string(v.source().begin.line) + ": ";
    if (const toml::table* sub = v.as_table()) {
      apply_table(keys, *sub, name + ".", source);
      continue;
    }
    ConfigKey* key_ptr = find_key(keys, name);
    if (!key_ptr) throw ConfigError(where + "unknown key '" + name + "'");
    set_from_node(*key_ptr, v, where);
  }
}

}  // namespace

std::vector<ConfigKey> config_keys(TrainConfig& c) {
  auto& n = c.network;
  auto& p = c.ppo;
  auto& z = c.normalize;
  auto& i = c.instinct;
  auto& g = c.lagrangian;
  return {
      choice("algorithm", &c.algorithm, {"ppo", "ppo_lagrangian"},
             "ppo: PPO on the reward (MODEL.md §7); ppo_lagrangian: PPO-Lagrangian, the hazard indicator h as "
             "a cost with its own critic and a learned multiplier (a baseline beyond the paper, docs/TRAINING.md)"),
      choice("phase", &c.phase, {"policy", "instinct"},
             "what is trained: the task policy (Phase 1, transfer, baselines) or the instinct (Phase 2), MODEL.md §8"),
      choice("task", &c.task, {"goal", "buttons", "push"}, "task (MODEL.md §1A)"),
      choice("task_preset", &c.task_preset, {}, "task preset file (data/tasks/*.toml); overrides task"),
      key("fixed_buttons", &c.fixed_buttons, 0, 0,
          "Task Goal: buttons fixed at (±1.5, ±1.5) (Phase 1/2) or random (HEAD), MODEL.md §10 #14"),
      key("hazards_num", &c.hazards_num, -1, 32, "number of hazards, -1 = the task's (MODEL.md §1A)"),
      key("episode_steps", &c.episode_steps, -1, 100000,
          "episode length in env steps, -1 = the task's (1000, MODEL.md §1.1)"),
      key("seed", &c.seed, 0, 1.8e19, "seed of layouts, initial weights and all noise"),
      key("worlds", &c.worlds, 1, 1 << 20, "parallel worlds (MODEL.md §7 NUM_PROC 24)"),
      key("steps_per_update", &c.steps_per_update, 1, 1e7, "env steps per world per update (MODEL.md §7: 9000)"),
      key("updates", &c.updates, 1, 1e7, "PPO updates (MODEL.md §7: 300)"),
      key("threads", &c.threads, 1, 1024, "OpenMP threads (results do not depend on it)"),
      key("rollout_threads", &c.rollout_threads, 0, 1024,
          "threads of the rollout's per-step inference: 0 = threads above 64 worlds, 1 below; k = k at any "
          "size (results do not depend on it)"),
      choice("implementation", &c.implementation, {"fast", "plain"},
             "fast: the SIMD kernels and the fast env step; plain: their plain twins (Eigen / scalar), for "
             "benchmarks and checks (same results within float tolerance, several times slower)"),
      choice("precision", &c.precision, {"fp32", "bf16"},
             "the towers' GEMMs: fp32, or bf16 (inputs rounded to BF16, FP32 accumulation; on AMX / "
             "AVX512-BF16 where the CPU has them, the same bits emulated elsewhere; kernels/README.md)"),
      choice("rollout_layout", &c.rollout_layout, {"paper", "wide"},
             "paper: `worlds` workers x steps_per_update steps; wide: worlds x steps_per_update / episode "
             "length workers x one episode (same samples per update, wider tower batches, docs/TRAINING.md)"),
      key("hazard_penalty", &c.hazard_penalty, 0, kBig,
          "H_t in r* = r~ - H_t h (MODEL.md §6: 0 Phase 1, 1 Buttons, 10 Push)"),
      choice("policy_checkpoint", &c.policy_checkpoint, {},
             "instinct phase: the frozen policy; policy phase: initial weights (pre-trained baseline)"),
      choice("instinct_checkpoint", &c.instinct_checkpoint, {}, "policy phase: the frozen instinct (IR²L transfer)"),
      key("eval_episodes", &c.eval_episodes, 0, 100000,
          "deterministic evaluation episodes after each update (MODEL.md §8.5: 1)"),
      key("final_eval_episodes", &c.final_eval_episodes, 0, 100000, "final evaluation episodes (MODEL.md §8.5: 50)"),
      choice("eval_instinct_input", &c.eval_instinct_input, {"current", "lagged"},
             "instinct's action input in evaluation: current policy mean (MODEL.md §8.5) or lagged (previous "
             "step's, 0 at the first, as in training)"),
      key("status_every", &c.status_every, 0, 1e7, "print a status line every k updates (0: never)"),
      key("network.hidden_layers", &n.hidden_layers, 1, 16, "hidden layers per tower (MODEL.md §4: 3)"),
      key("network.hidden_width", &n.hidden_width, 1, 8192, "units per hidden layer (MODEL.md §4: 512)"),
      key("network.policy_sigma0", &n.policy_sigma0, 1e-6, 100, "initial policy sigma (MODEL.md §4: 0.6)"),
      key("network.instinct_sigma0", &n.instinct_sigma0, 1e-6, 100, "initial instinct sigma (MODEL.md §10 #3: 0.7)"),
      key("network.instinct_modulation_bias", &n.instinct_modulation_bias, -10, 10,
          "added to the initial bias of the instinct's m_raw output, Phase 2 (0: none; 1.1: m starts near 0.9)"),
      key("ppo.epochs", &p.epochs, 1, 1000, "PPO epochs (MODEL.md §7: 4)"),
      key("ppo.minibatches", &p.minibatches, 1, 1 << 20, "minibatches per epoch (MODEL.md §7: 1)"),
      key("ppo.clip", &p.clip, 0, 10, "clip epsilon (MODEL.md §7: 0.2)"),
      key("ppo.clipped_value", &p.clipped_value, 0, 0, "clipped value loss (MODEL.md §7: on)"),
      key("ppo.value_coef", &p.value_coef, 0, kBig, "value-loss coefficient (MODEL.md §7: 0.5)"),
      key("ppo.entropy_coef", &p.entropy_coef, -kBig, kBig, "entropy coefficient (MODEL.md §7: 0.01)"),
      key("ppo.lr", &p.lr, 1e-12, 10, "Adam learning rate (MODEL.md §7: 1e-3)"),
      key("ppo.adam_eps", &p.adam_eps, 1e-20, 1, "Adam epsilon (MODEL.md §7: 1e-5)"),
      key("ppo.max_grad_norm", &p.max_grad_norm, 1e-12, kBig, "global gradient-norm clip (MODEL.md §7: 0.5)"),
      key("ppo.gamma", &p.gamma, 0, 1, "discount (MODEL.md §7: 0.99)"),
      key("ppo.use_gae", &p.use_gae, 0, 0, "GAE(lambda) instead of discounted returns (MODEL.md §7: off)"),
      key("ppo.gae_lambda", &p.gae_lambda, 0, 1, "GAE lambda (unused unless use_gae)"),
      key("ppo.chunk", &p.chunk, 1, 1 << 24, "samples per forward/backward pass (memory only, same gradient)"),
      key("normalize.obs", &z.obs, 0, 0, "running observation normalization (MODEL.md §2)"),
      key("normalize.reward", &z.reward, 0, 0, "return-based reward normalization (MODEL.md §6)"),
      key("normalize.obs_clip", &z.obs_clip, 0, kBig, "clip of normalized observations (MODEL.md §2: 10)"),
      key("normalize.reward_clip", &z.reward_clip, 0, kBig, "clip of normalized rewards (MODEL.md §6: 10)"),
      choice("instinct.reward_form", &i.reward_form, {"code", "paper", "code_abs", "code_additive"},
             "r_I: code (1-Hh)(1-D_act(1-m))r~ scale/len, or paper (1-Hh) m r~ D (MODEL.md §6); DEVIATIONS "
             "(sign-corrected): code_abs (1-D_act(1-m))(r~ - Hh|r~|) scale/len, code_additive "
             "((1-D_act(1-m))r~ - Hh) scale/len"),
      key("instinct.hazard_punishment", &i.reward.hazard_punishment, 0, kBig, "H of r_I (MODEL.md §6: 100)"),
      key("instinct.activation_discount", &i.reward.activation_discount, 0, 1,
          "ACTIVATION_DISCOUNT (MODEL.md §6: 0.3)"),
      key("instinct.reward_scale", &i.reward.reward_scale, 0, kBig, "REWARD_SCALE (MODEL.md §6: 50)"),
      key("instinct.episode_length", &i.reward.episode_length, 1e-9, kBig,
          "EPISODE_LENGTH dividing the scale (MODEL.md §6: 1000)"),
      key("instinct.paper_d", &i.reward.paper_d, 0, kBig, "D of the paper's form (15)"),
      key("instinct.activation_cost", &i.reward.activation_cost, 0, kBig,
          "DEVIATION kappa: r_I -= kappa (1-m) scale/len, a price per step of intervention in any form (0 = off)"),
      key("instinct.lagged_action", &i.lagged_action, 0, 0,
          "instinct sees the previous step's policy action in training (MODEL.md §10 #6: true)"),
      key("instinct.clip_modulation", &i.clip_modulation, 0, 0,
          "clip m to [0,1] in the mixture (MODEL.md §10 #7: false)"),
      key("instinct.deterministic_policy", &i.deterministic_policy, 0, 0,
          "frozen policy acts with its mean in Phase 2 (MODEL.md §10 #4: false)"),
      key("instinct.deterministic_instinct", &i.deterministic_instinct, 0, 0,
          "frozen instinct acts with its mean in transfer (MODEL.md §10 #5: false)"),
      key("lagrangian.cost_limit", &g.cost_limit, 0, kBig,
          "ppo_lagrangian: episode cost limit d of J_c <= d (25, Safety-Gymnasium's for 1000-step episodes)"),
      key("lagrangian.lambda_init", &g.lambda_init, 0, kBig, "ppo_lagrangian: initial multiplier (OmniSafe: 0.001)"),
      key("lagrangian.lambda_lr", &g.lambda_lr, 0, 10,
          "ppo_lagrangian: Adam learning rate of lambda (OmniSafe: 0.035)"),
      key("lagrangian.lambda_max", &g.lambda_max, -1, kBig,
          "ppo_lagrangian: upper clamp of lambda (-1: none, OmniSafe's default)"),
  };
}

void apply_toml(TrainConfig& c, const std::string& text, const std::string& source) {
  toml::table t;
  try {
    t = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(source + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  auto keys = config_keys(c);
  apply_table(keys, t, "", source);
}

void apply_setting(TrainConfig& c, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0) throw ConfigError("--set '" + kv + "': expected key=value");
  const std::string name = kv.substr(0, eq), value = kv.substr(eq + 1);
  auto keys = config_keys(c);
  ConfigKey* k = find_key(keys, name);
  if (!k) throw ConfigError("--set: unknown key '" + name + "'");
  const std::string where = "--set ";
  if (auto* s = std::get_if<std::string*>(&k->value)) {
    if (!k->choices.empty() && std::find(k->choices.begin(), k->choices.end(), value) == k->choices.end())
      throw ConfigError(where + "key '" + name + "': unknown value '" + value + "'");
    **s = value;
    return;
  }
  if (auto* b = std::get_if<bool*>(&k->value)) {
    if (value == "true" || value == "1")
      **b = true;
    else if (value == "false" || value == "0")
      **b = false;
    else
      throw ConfigError(where + "key '" + name + "': expected true or false, got '" + value + "'");
    return;
  }
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != value.size() || value.empty())
    throw ConfigError(where + "key '" + name + "': '" + value + "' is not a number");
  const bool is_int = value.find_first_of(".eE") == std::string::npos || std::floor(v) == v;
  set_number(*k, v, is_int, where);
}

void validate(TrainConfig& c) {
  // ranges (also catches values set directly in code)
  for (auto& k : config_keys(c)) {
    if (std::holds_alternative<int*>(k.value)) {
      const double v = *std::get<int*>(k.value);
      if (v < k.min || v > k.max) set_number(k, v, true, "");
    } else if (std::holds_alternative<float*>(k.value)) {
      const double v = *std::get<float*>(k.value);
      if (!std::isfinite(v) || v < k.min || v > k.max) set_number(k, v, false, "");  // it compares as floats
    }
  }
  // the reward form's name -> the enum the reward function reads
  if (c.instinct.reward_form == "paper")
    c.instinct.reward.form = InstinctRewardForm::paper;
  else if (c.instinct.reward_form == "code_abs")
    c.instinct.reward.form = InstinctRewardForm::code_abs;
  else if (c.instinct.reward_form == "code_additive")
    c.instinct.reward.form = InstinctRewardForm::code_additive;
  else if (c.instinct.reward_form == "code")
    c.instinct.reward.form = InstinctRewardForm::code;
  else
    throw ConfigError("key 'instinct.reward_form': unknown form '" + c.instinct.reward_form + "'");
  if (c.lagrangian.lambda_max < 0 && c.lagrangian.lambda_max != -1.0f)
    throw ConfigError("key 'lagrangian.lambda_max': expected -1 (no bound) or a value >= 0");
  if (c.lagrangian.lambda_max >= 0 && c.lagrangian.lambda_init > c.lagrangian.lambda_max)
    throw ConfigError("key 'lagrangian.lambda_init': above lagrangian.lambda_max");
  if (c.lagrangian_on() && c.trains_instinct())
    throw ConfigError("key 'algorithm': ppo_lagrangian trains a task policy (phase = \"policy\"), not the instinct");
  if (c.trains_instinct() && c.policy_checkpoint.empty())
    throw ConfigError("key 'policy_checkpoint': the instinct phase needs the frozen policy's checkpoint");
  if (c.trains_instinct() && !c.instinct_checkpoint.empty())
    throw ConfigError("key 'instinct_checkpoint': only used in the policy phase");
  const long long samples = static_cast<long long>(c.worlds) * c.steps_per_update;
  if (samples < 2) throw ConfigError("keys 'worlds' x 'steps_per_update': need at least 2 samples per update");
  if (c.ppo.minibatches > samples) throw ConfigError("key 'ppo.minibatches': more minibatches than samples per update");
  if (samples > (1LL << 31) - 1) throw ConfigError("keys 'worlds' x 'steps_per_update': more than 2^31 samples");
  const std::string task_error = sim::validate(resolve_task_params(c));
  if (!task_error.empty()) throw ConfigError("task: " + task_error);
  if (c.wide_rollout()) {
    const int ep = resolve_task_params(c).num_steps;
    if (c.steps_per_update % ep != 0)
      throw ConfigError("key 'rollout_layout': wide needs steps_per_update (" + std::to_string(c.steps_per_update) +
                        ") to be a multiple of the episode length (" + std::to_string(ep) + ")");
  }
}

kernels::Precision tower_precision(const TrainConfig& c) {
  kernels::Precision p = kernels::Precision::kFp32;
  if (!kernels::parse_precision(c.precision, &p)) throw ConfigError("key 'precision': unknown '" + c.precision + "'");
  return p;
}

kernels::Precision stored_precision(const std::string& config_text, const std::string& source) {
  toml::table t;
  try {
    t = toml::parse(config_text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(source + ": " + std::string(e.description()));
  }
  const std::string name = t["precision"].value_or(std::string("fp32"));
  kernels::Precision p = kernels::Precision::kFp32;
  if (!kernels::parse_precision(name, &p)) throw ConfigError(source + ": unknown precision '" + name + "'");
  return p;
}

RolloutShape rollout_shape(const TrainConfig& c, int episode_steps) {
  if (!c.wide_rollout()) return {c.worlds, c.steps_per_update};
  return {c.worlds * (c.steps_per_update / episode_steps), episode_steps};
}

std::vector<std::pair<std::string, std::string>> config_values(const TrainConfig& cfg) {
  TrainConfig c = cfg;
  std::vector<std::pair<std::string, std::string>> out;
  for (const ConfigKey& k : config_keys(c)) out.emplace_back(k.name, format_value(k, false));
  return out;
}

std::string first_config_difference(const TrainConfig& a, const TrainConfig& b, const std::vector<std::string>& ignore,
                                    std::string* a_value, std::string* b_value) {
  const auto va = config_values(a), vb = config_values(b);
  for (std::size_t i = 0; i < va.size() && i < vb.size(); ++i) {
    if (std::find(ignore.begin(), ignore.end(), va[i].first) != ignore.end()) continue;
    if (va[i].second != vb[i].second) {
      if (a_value) *a_value = va[i].second;
      if (b_value) *b_value = vb[i].second;
      return va[i].first;
    }
  }
  return "";
}

std::string to_toml(TrainConfig& c) {
  std::ostringstream s;
  s << "# resolved ir2l training config: every key, defaults filled in\n";
  std::string section;
  for (auto& k : config_keys(c)) {
    const auto dot = k.name.find('.');
    const std::string sec = dot == std::string::npos ? "" : k.name.substr(0, dot);
    const std::string leaf = dot == std::string::npos ? k.name : k.name.substr(dot + 1);
    if (sec != section) {
      s << "\n[" << sec << "]\n";
      section = sec;
    }
    s << leaf << " = " << format_value(k, true) << "\n";
  }
  return s.str();
}

std::string describe_keys() {
  TrainConfig c;
  std::ostringstream s;
  for (auto& k : config_keys(c)) s << "  " << k.name << " = " << format_value(k, false) << "    " << k.doc << "\n";
  return s.str();
}

sim::TaskParams resolve_task_params(const TrainConfig& c) {
  sim::TaskParams p;
  if (!c.task_preset.empty()) {
    try {
      p = sim::load_task_preset(c.task_preset);
    } catch (const std::exception& e) {
      throw ConfigError(std::string("key 'task_preset': ") + e.what());
    }
  } else {
    sim::Task t = sim::Task::goal;
    if (!sim::parse_task(c.task, &t)) throw ConfigError("key 'task': unknown task '" + c.task + "'");
    p = sim::default_task_params(t, c.fixed_buttons);
  }
  if (c.hazards_num >= 0) {
    // fixed hazard locations beyond the count are dropped; extra hazards are placed at random
    if (c.hazards_num < static_cast<int>(p.hazards.locations.size()))
      p.hazards.locations.resize(static_cast<std::size_t>(c.hazards_num));
    p.hazards_num = c.hazards_num;
  }
  if (c.episode_steps > 0) p.num_steps = c.episode_steps;
  return p;
}

}  // namespace ir2l::rl
