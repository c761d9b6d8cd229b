#include "rl/composition.h"

#include <cstddef>

namespace ir2l::rl {

void compose_actions(const float* a_policy, const float* instinct_out, int ld, int N, bool clip_modulation,
                     float* a_final, float* m) {
  const std::size_t l = static_cast<std::size_t>(ld);
  for (int n = 0; n < N; ++n) {
    const float mod = modulation(instinct_out[2 * l + n], clip_modulation);
    m[n] = mod;
    for (std::size_t j = 0; j < 2; ++j)
      a_final[j * l + n] = mod * a_policy[j * l + n] + (1.0f - mod) * instinct_out[j * l + n];
  }
}

}  // namespace ir2l::rl
