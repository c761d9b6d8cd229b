// The output buffers of one BatchEnv step, shared by the batch-env tests.
#pragma once

#include <cstdint>
#include <vector>

#include "common/aligned.h"
#include "sim/batch_env.h"
#include "sim/observation_layout.h"

namespace ir2l::sim::test {

using Buffer = AlignedVector<float>;

struct Outputs {
  explicit Outputs(int stride)
      : obs(static_cast<size_t>(kObsDim) * static_cast<size_t>(stride)),
        terminal(obs.size()),
        reward(static_cast<size_t>(stride)),
        cost(reward.size()),
        done(reward.size()) {}
  StepOutput view() { return {obs.data(), reward.data(), cost.data(), done.data(), terminal.data(), nullptr}; }
  Buffer obs, terminal, reward, cost;
  std::vector<uint8_t> done;
};

}  // namespace ir2l::sim::test
