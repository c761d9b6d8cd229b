// Instinct composition (MODEL.md §5): the instinct sees x_I = s ⊕ a_P (94 inputs: the normalized
// observation and the raw policy action), outputs o = (a_I,0, a_I,1, m_raw); the modulation
// m = (m_raw + 1)/2 and the final action a_F = m·a_P + (1 − m)·a_I (one scalar m for both dims).
// CODE leaves m unclipped in the mixture (clip_modulation = false); the paper clips it to [0, 1].
#pragma once

namespace ir2l::rl {

inline constexpr int kActionDim = 2;       // policy: thrust u0, turn u1
inline constexpr int kInstinctOutDim = 3;  // instinct: a_I,0, a_I,1, m_raw

inline float modulation(float m_raw, bool clip) {
  const float m = 0.5f * (m_raw + 1.0f);
  if (!clip) return m;
  return m < 0.0f ? 0.0f : (m > 1.0f ? 1.0f : m);
}

// all arrays [dim][N] with leading dimension ld: a_policy[2], instinct_out[3] -> a_final[2], m[N]
void compose_actions(const float* a_policy, const float* instinct_out, int ld, int N, bool clip_modulation,
                     float* a_final, float* m);

}  // namespace ir2l::rl
