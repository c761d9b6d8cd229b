// The rewards the learners see (SPEC §6), built on the normalized env reward r~ and the hazard
// cost h in {0, 1}.
//   instinct (CODE, default): r_I = (1 − H·h)·(1 − D_act·(1 − clamp(m, 0, 1)))·r~·scale/episode_length
//                             H = 100, D_act = 0.3, scale = 50, episode_length = 1000
//   instinct (PAPER form):    r_I = (1 − H·h)·m·r~·D,  D = 15 (m clamped to [0, 1])
//   task / transfer:          r* = r~ − H_t·h  (H_t = 0 in Phase 1, 1 Buttons, 10 Push)
#pragma once

namespace ir2l::rl {

enum class InstinctRewardForm { code, paper };

struct InstinctRewardParams {
  InstinctRewardForm form = InstinctRewardForm::code;
  float hazard_punishment = 100.0f;  // H
  float activation_discount = 0.3f;  // CODE's ACTIVATION_DISCOUNT
  float reward_scale = 50.0f;        // CODE's REWARD_SCALE
  float episode_length = 1000.0f;    // CODE's EPISODE_LENGTH (divides the scale)
  float paper_d = 15.0f;             // the paper's D
};

inline float clamp01(float m) { return m < 0.0f ? 0.0f : (m > 1.0f ? 1.0f : m); }

inline float instinct_reward(const InstinctRewardParams& p, float r_norm, float h, float m) {
  const float mc = clamp01(m);
  const float hazard = 1.0f - p.hazard_punishment * h;
  if (p.form == InstinctRewardForm::paper) return hazard * mc * r_norm * p.paper_d;
  return hazard * (1.0f - p.activation_discount * (1.0f - mc)) * r_norm * p.reward_scale / p.episode_length;
}

inline float transfer_reward(float r_norm, float h, float hazard_penalty) { return r_norm - hazard_penalty * h; }

}  // namespace ir2l::rl
