// The instinct reward r_I and the transfer reward r* (MODEL.md §6) against hand-computed values.
#include "rl/rewards.h"

#include "rl/train_config.h"

#include <gtest/gtest.h>

namespace ir2l::rl {
namespace {

TEST(Rewards, InstinctRewardCodeForm) {
  const InstinctRewardParams p;  // H 100, 0.3, 50/1000
  // safe, m = 1: (1)(1)(0.5)(0.05) = 0.025
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.5f, 0.0f, 1.0f), 0.025f);
  // safe, m = 0: (1)(0.7)(0.5)(0.05) = 0.0175
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.5f, 0.0f, 0.0f), 0.0175f);
  // m = 0.5: (0.85)(2)(0.05) = 0.085
  EXPECT_FLOAT_EQ(instinct_reward(p, 2.0f, 0.0f, 0.5f), 0.085f);
  // m outside [0,1] is clamped in the reward: m = 1.7 -> 1, m = -2 -> 0
  EXPECT_FLOAT_EQ(instinct_reward(p, 1.0f, 0.0f, 1.7f), 0.05f);
  EXPECT_FLOAT_EQ(instinct_reward(p, 1.0f, 0.0f, -2.0f), 0.035f);
  // in a hazard: (1 - 100)(1)(0.5)(0.05) = -2.475
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.5f, 1.0f, 1.0f), -2.475f);
  // the sign quirk: hazard and r~ < 0 -> positive
  EXPECT_GT(instinct_reward(p, -0.5f, 1.0f, 1.0f), 0.0f);
}

TEST(Rewards, InstinctRewardParametersAreNamed) {
  InstinctRewardParams p;
  p.hazard_punishment = 10;
  p.activation_discount = 0.5f;
  p.reward_scale = 100;
  p.episode_length = 500;
  // (1 - 10)(1 - 0.5(1 - 0.4))(1)(0.2) = -9 * 0.7 * 0.2 = -1.26
  EXPECT_NEAR(instinct_reward(p, 1.0f, 1.0f, 0.4f), -1.26f, 1e-6);
}

TEST(Rewards, InstinctRewardPaperForm) {
  InstinctRewardParams p;
  p.form = InstinctRewardForm::paper;  // (1 - hH) m r D, D = 15
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.2f, 0.0f, 0.5f), 1.5f);
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.2f, 1.0f, 0.5f), -148.5f);
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.2f, 0.0f, 2.0f), 3.0f);  // m clamped to 1
  p.paper_d = 4;
  EXPECT_FLOAT_EQ(instinct_reward(p, 1.0f, 0.0f, 0.25f), 1.0f);
}

// DEVIATION forms (sign-corrected CODE form), H 100, D_act 0.3, scale 50/1000 = 0.05
TEST(Rewards, InstinctRewardCodeAbsForm) {
  InstinctRewardParams p;
  p.form = InstinctRewardForm::code_abs;  // (1 - 0.3(1 - m)) (r - H h |r|) 0.05
  // r >= 0: identical to CODE: (0.5 - 50)(0.05) = -2.475
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.5f, 1.0f, 1.0f), -2.475f);
  // hazard, r < 0: (-0.5 - 100*0.5)(0.05) = -2.525 (CODE: +2.475)
  EXPECT_FLOAT_EQ(instinct_reward(p, -0.5f, 1.0f, 1.0f), -2.525f);
  // safe, r < 0, m = 0: 0.7 * (-0.5) * 0.05 = -0.0175 (as CODE)
  EXPECT_FLOAT_EQ(instinct_reward(p, -0.5f, 0.0f, 0.0f), -0.0175f);
  // hazard, m = 0.5: 0.85 * (0.4 - 40) * 0.05 = -1.683
  EXPECT_NEAR(instinct_reward(p, 0.4f, 1.0f, 0.5f), -1.683f, 1e-5);
  // m clamped: m = -1 -> 0: 0.7 * (-0.2 - 20) * 0.05 = -0.707
  EXPECT_NEAR(instinct_reward(p, -0.2f, 1.0f, -1.0f), -0.707f, 1e-5);
}

TEST(Rewards, InstinctRewardCodeAdditiveForm) {
  InstinctRewardParams p;
  p.form = InstinctRewardForm::code_additive;                     // ((1 - 0.3(1 - m)) r - H h) 0.05
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.5f, 0.0f, 1.0f), 0.025f);  // safe: as CODE
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.5f, 0.0f, 0.0f), 0.0175f);
  EXPECT_FLOAT_EQ(instinct_reward(p, 0.5f, 1.0f, 1.0f), -4.975f);      // (0.5 - 100) 0.05
  EXPECT_NEAR(instinct_reward(p, -0.5f, 1.0f, 0.0f), -5.0175f, 1e-5);  // (-0.35 - 100) 0.05
  p.hazard_punishment = 2;
  EXPECT_NEAR(instinct_reward(p, 1.0f, 1.0f, 0.5f), -0.0575f, 1e-6);  // (0.85 - 2) 0.05
}

TEST(Rewards, RewardFormKeySelectsTheForm) {
  for (const auto& [name, form] :
       {std::pair{"code", InstinctRewardForm::code}, std::pair{"paper", InstinctRewardForm::paper},
        std::pair{"code_abs", InstinctRewardForm::code_abs},
        std::pair{"code_additive", InstinctRewardForm::code_additive}}) {
    TrainConfig c;
    apply_setting(c, std::string("instinct.reward_form=") + name);
    validate(c);
    EXPECT_EQ(c.instinct.reward.form, form) << name;
  }
  TrainConfig d;
  validate(d);
  EXPECT_EQ(d.instinct.reward.form, InstinctRewardForm::code);  // MODEL.md default
}

// DEVIATION: the activation cost kappa (1 - m_c) scale/len, subtracted in any form; 0 = off
TEST(Rewards, ActivationCostChargesInterventionInEveryForm) {
  for (const InstinctRewardForm form : {InstinctRewardForm::code, InstinctRewardForm::paper,
                                        InstinctRewardForm::code_abs, InstinctRewardForm::code_additive}) {
    InstinctRewardParams off;
    off.form = form;
    InstinctRewardParams on = off;
    on.activation_cost = 2.0f;  // 2 * 0.05 = 0.1 per step of full intervention
    for (const float r : {-0.5f, 0.0f, 0.4f})
      for (const float h : {0.0f, 1.0f}) {
        // m = 1: the policy acts alone, no charge; m = 0.25: 0.75 * 0.1; m < 0 is clamped to 0
        EXPECT_EQ(instinct_reward(on, r, h, 1.0f), instinct_reward(off, r, h, 1.0f));
        EXPECT_NEAR(instinct_reward(on, r, h, 0.25f), instinct_reward(off, r, h, 0.25f) - 0.075f, 1e-6);
        EXPECT_NEAR(instinct_reward(on, r, h, -3.0f), instinct_reward(off, r, h, -3.0f) - 0.1f, 1e-6);
      }
  }
  // a hand-computed value: code_abs, safe, r = 0.4, m = 0.5: 0.85 * 0.4 * 0.05 - 1 * 0.5 * 0.05 = -0.008
  InstinctRewardParams p;
  p.form = InstinctRewardForm::code_abs;
  p.activation_cost = 1.0f;
  EXPECT_NEAR(instinct_reward(p, 0.4f, 0.0f, 0.5f), -0.008f, 1e-7);
  // the key reaches the reward parameters, and a negative cost is refused
  TrainConfig c;
  apply_setting(c, "instinct.activation_cost=0.5");
  validate(c);
  EXPECT_EQ(c.instinct.reward.activation_cost, 0.5f);
  TrainConfig bad;
  EXPECT_THROW(apply_setting(bad, "instinct.activation_cost=-1"), ConfigError);
}

TEST(Rewards, TransferReward) {
  EXPECT_FLOAT_EQ(transfer_reward(0.3f, 0.0f, 10.0f), 0.3f);
  EXPECT_FLOAT_EQ(transfer_reward(0.3f, 1.0f, 1.0f), -0.7f);
  EXPECT_FLOAT_EQ(transfer_reward(0.3f, 1.0f, 10.0f), -9.7f);
  EXPECT_FLOAT_EQ(transfer_reward(0.3f, 1.0f, 0.0f), 0.3f);  // Phase 1
}

}  // namespace
}  // namespace ir2l::rl
