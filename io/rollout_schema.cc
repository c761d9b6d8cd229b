#include "io/rollout_schema.h"

#include <nlohmann/json.hpp>

#include "sim/observation_layout.h"

namespace ir2l::io {

std::string observation_layout_json() {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& b : sim::kObsLayout) j.push_back({{"name", b.name}, {"offset", b.offset}, {"size", b.size}});
  return j.dump();
}

}  // namespace ir2l::io
