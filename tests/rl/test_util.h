// Small configs shared by the rl tests.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include <cstring>

#include "rl/actor_critic.h"
#include "rl/train_config.h"
#include "rl/trainer.h"

namespace ir2l::rl::test {

// a tiny, fast config: 3x16 towers, 4 worlds, 200-step episodes
inline TrainConfig tiny_config() {
  TrainConfig c;
  c.network.hidden_width = 16;
  c.worlds = 4;
  c.episode_steps = 200;
  c.steps_per_update = 200;
  c.updates = 2;
  c.eval_episodes = 1;
  c.final_eval_episodes = 2;
  c.status_every = 0;
  return c;
}

// both towers' parameters bit for bit
inline bool same_params(const ActorCritic& a, const ActorCritic& b) {
  return a.actor.params.size() == b.actor.params.size() && a.critic.params.size() == b.critic.params.size() &&
         std::memcmp(a.actor.params.data(), b.actor.params.data(), a.actor.params.size() * sizeof(float)) == 0 &&
         std::memcmp(a.critic.params.data(), b.critic.params.data(), a.critic.params.size() * sizeof(float)) == 0;
}

// the same run twice: into `full` uninterrupted, into `part` stopped after `first` updates and resumed
// trains tiny_config()'s policy for one update into `dir`; returns the config of a Phase-2 run on it
inline TrainConfig phase2_on_a_trained_policy(const std::string& dir) {
  TrainConfig c = tiny_config();
  c.updates = 1;
  TrainOptions o;
  o.out_dir = dir;
  train(c, o);
  c.phase = "instinct";
  c.policy_checkpoint = dir + "/checkpoint.bin";
  return c;
}

inline void train_full_and_resumed(const TrainConfig& c, int first, const std::string& full, const std::string& part) {
  TrainOptions o1;
  o1.out_dir = full;
  train(c, o1);
  TrainConfig c1 = c;
  c1.updates = first;
  TrainOptions o2;
  o2.out_dir = part;
  train(c1, o2);
  o2.resume = true;
  train(c, o2);
}

// a pipeline preset at tiny_config()'s scale (every stage and transfer run 2 updates) after the
// given [pipeline] section
inline std::string micro_preset(const std::string& pipeline_section) {
  return pipeline_section + R"(
[common]
threads = 1
worlds = 4
episode_steps = 200
steps_per_update = 200
eval_episodes = 1
final_eval_episodes = 2
status_every = 0

[common.network]
hidden_width = 16

[phase1]
updates = 2

[phase2]
updates = 2

[pretrain]
updates = 2

[transfer]
updates = 2
)";
}

inline std::string temp_dir(const std::string& name) {
  // the pid keeps concurrent runs of the suite (several build folders, ctest -j) apart
  const auto p = std::filesystem::temp_directory_path() / ("ir2l_rl_test_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  return p.string();
}

}  // namespace ir2l::rl::test
