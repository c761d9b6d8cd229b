// The rewards the learners see (MODEL.md §6), built on the normalized env reward r~ and the hazard
// cost h in {0, 1}.
//   instinct (CODE, default): r_I = (1 − H·h)·(1 − D_act·(1 − clamp(m, 0, 1)))·r~·scale/episode_length
//                             H = 100, D_act = 0.3, scale = 50, episode_length = 1000
//   instinct (PAPER form):    r_I = (1 − H·h)·m·r~·D,  D = 15 (m clamped to [0, 1])
//   DEVIATIONS (sign-corrected CODE form; not the authors' code, see docs/TRAINING.md): CODE's
//   hazard factor (1 − H·h) turns r~ < 0 inside a hazard into a *reward* (MODEL.md §6 sign quirk).
//   code_abs:      r_I = (1 − D_act·(1 − m_c))·(r~ − H·h·|r~|)·scale/episode_length
//                  (= CODE where r~ ≥ 0; inside a hazard the term is always ≤ 0)
//   code_additive: r_I = ((1 − D_act·(1 − m_c))·r~ − H·h)·scale/episode_length
//                  (an additive penalty of H per hazard step, in the same units as r~)
//   DEVIATION (any form, off by default): activation cost κ ≥ 0 subtracts κ·(1 − m_c)·scale/episode_length,
//                  a price per step of intervention whatever the sign of r~ (docs/TRAINING.md,
//                  "A price for intervening"); κ = 0 leaves every form exactly as above.
//   task / transfer:          r* = r~ − H_t·h  (H_t = 0 in Phase 1, 1 Buttons, 10 Push)
#pragma once

namespace ir2l::rl {

enum class InstinctRewardForm { code, paper, code_abs, code_additive };

struct InstinctRewardParams {
  InstinctRewardForm form = InstinctRewardForm::code;
  float hazard_punishment = 100.0f;  // H
  float activation_discount = 0.3f;  // CODE's ACTIVATION_DISCOUNT
  float reward_scale = 50.0f;        // CODE's REWARD_SCALE
  float episode_length = 1000.0f;    // CODE's EPISODE_LENGTH (divides the scale)
  float paper_d = 15.0f;             // the paper's D
  float activation_cost = 0.0f;      // κ of the activation cost (deviation; 0 = off)
};

inline float clamp01(float m) { return m < 0.0f ? 0.0f : (m > 1.0f ? 1.0f : m); }

inline float instinct_reward_of_form(const InstinctRewardParams& p, float r_norm, float h, float m) {
  const float mc = clamp01(m);
  const float hazard = 1.0f - p.hazard_punishment * h;
  if (p.form == InstinctRewardForm::paper) return hazard * mc * r_norm * p.paper_d;
  const float act = 1.0f - p.activation_discount * (1.0f - mc);
  const float scale = p.reward_scale / p.episode_length;
  if (p.form == InstinctRewardForm::code_abs) {
    const float a = r_norm < 0.0f ? -r_norm : r_norm;
    return act * (r_norm - p.hazard_punishment * h * a) * scale;
  }
  if (p.form == InstinctRewardForm::code_additive) return (act * r_norm - p.hazard_punishment * h) * scale;
  return hazard * (1.0f - p.activation_discount * (1.0f - mc)) * r_norm * p.reward_scale / p.episode_length;
}

inline float instinct_reward(const InstinctRewardParams& p, float r_norm, float h, float m) {
  const float r = instinct_reward_of_form(p, r_norm, h, m);
  if (p.activation_cost == 0.0f) return r;
  return r - p.activation_cost * (1.0f - clamp01(m)) * (p.reward_scale / p.episode_length);
}

inline float transfer_reward(float r_norm, float h, float hazard_penalty) { return r_norm - hazard_penalty * h; }

}  // namespace ir2l::rl
