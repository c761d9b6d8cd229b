// Small configs shared by the rl tests.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include <cstring>

#include "rl/actor_critic.h"
#include "rl/train_config.h"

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

inline std::string temp_dir(const std::string& name) {
  // the pid keeps concurrent runs of the suite (several build folders, ctest -j) apart
  const auto p = std::filesystem::temp_directory_path() / ("ir2l_rl_test_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  return p.string();
}

}  // namespace ir2l::rl::test
