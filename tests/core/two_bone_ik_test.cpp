#include "embody/core/two_bone_ik.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>

#include <embody_test_matchers.h>

namespace embody::core {
namespace {

const glm::vec3 kRoot{0.f, 1.f, 0.f};
const glm::vec3 kDown{0.f, -1.f, 0.f};

TEST(TwoBoneIk, ReachesAReachableTargetWithExactSegmentLengths) {
  const glm::vec3 target{0.1f, 0.4f, 0.2f};
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, target, 0.45f, 0.42f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_TRUE(r.reached);
  EXPECT_VEC3_NEAR(r.end_ws, target, 1e-6f);
  EXPECT_NEAR(glm::length(r.mid_ws - kRoot), 0.45f, 1e-5f);
  EXPECT_NEAR(glm::length(r.end_ws - r.mid_ws), 0.42f, 1e-5f);
}

TEST(TwoBoneIk, BendsTowardsThePole) {
  const glm::vec3 target{0.f, 0.3f, 0.f};
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, target, 0.45f, 0.42f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_GT(r.mid_ws.z, 0.1f);
  EXPECT_NEAR(r.mid_ws.x, 0.f, 1e-6f);
}

TEST(TwoBoneIk, ReportsATargetBeyondReachAndPointsAtIt) {
  const glm::vec3 target{0.f, -1.f, 0.f};  // 2 m away, chain is 0.87 m
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, target, 0.45f, 0.42f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_FALSE(r.reached);
  EXPECT_NEAR(glm::length(r.end_ws - kRoot), 0.87f, 1e-4f);
  EXPECT_VEC3_NEAR(glm::normalize(r.end_ws - kRoot), kDown, 1e-5f);
}

TEST(TwoBoneIk, ReportsATargetTooCloseForUnequalBones) {
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, kRoot + glm::vec3(0.f, -0.01f, 0.f), 0.45f,
                                              0.30f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_FALSE(r.reached);
  EXPECT_NEAR(glm::length(r.end_ws - kRoot), 0.15f, 1e-4f);
}

TEST(TwoBoneIk, TargetOnTheRootUsesTheFallbackAxisAndStaysFinite) {
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, kRoot, 0.45f, 0.42f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_FALSE(r.reached);  // closer than |upper - lower|
  EXPECT_TRUE(std::isfinite(r.mid_ws.x) && std::isfinite(r.mid_ws.y) && std::isfinite(r.mid_ws.z));
}

TEST(TwoBoneIk, PoleParallelToTheChainStillGivesAFiniteBend) {
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, {0.f, 0.4f, 0.f}, 0.45f, 0.42f, kDown, kDown);
  EXPECT_TRUE(r.reached);
  EXPECT_NEAR(glm::length(r.mid_ws - kRoot), 0.45f, 1e-5f);
  EXPECT_VEC3_NEAR(r.end_ws, glm::vec3(0.f, 0.4f, 0.f), 1e-6f);
}

TEST(ExpOfNonpositive, MatchesLibmWithinAFewUlpsAndIsZeroFarDown) {
  double worst = 0.0;
  for (int i = 0; i <= 20000; ++i) {
    const float x = -20.f * float(i) / 20000.f;
    const double exact = std::exp(double(x));
    worst = std::max(worst, std::fabs(double(exp_of_nonpositive(x)) - exact) / exact);
  }
  std::printf("exp_of_nonpositive on [-20, 0]: worst relative error %.2e\n", worst);
  EXPECT_LT(worst, 3e-7);
  EXPECT_EQ(exp_of_nonpositive(0.f), 1.f);
  EXPECT_EQ(exp_of_nonpositive(-100.f), 0.f);
  EXPECT_EQ(exp_of_nonpositive(std::nanf("")), 0.f);
}

TEST(SoftReach, IsTheDistanceUntilTheSoftZoneThenApproachesTheChainLengthSmoothly) {
  const float chain = 0.9f;
  const float soft = 0.04f;
  EXPECT_FLOAT_EQ(soft_reach_m(0.5f, chain, soft), 0.5f);
  EXPECT_FLOAT_EQ(soft_reach_m(chain - soft, chain, soft), chain - soft);
  // At full reach the chain is (1/e) of the soft zone short of straight; far beyond, it is
  // straight.
  EXPECT_NEAR(soft_reach_m(chain, chain, soft), chain - soft / 2.7182818f, 1e-5f);
  EXPECT_NEAR(soft_reach_m(2.f, chain, soft), chain, 1e-5f);
  EXPECT_FLOAT_EQ(soft_reach_m(1.f, chain, 0.f), 1.f);  // off
  // Continuous, increasing, and never steeper than the distance itself.
  float previous = soft_reach_m(0.8f, chain, soft);
  for (float d = 0.8f; d < 1.0f; d += 0.001f) {
    const float r = soft_reach_m(d + 0.001f, chain, soft);
    EXPECT_GE(r, previous);
    EXPECT_LE(r - previous, 0.001f + 1e-6f);
    previous = r;
  }
}

TEST(SoftReach, TheKneeDoesNotPopAsTheTargetPassesFullExtension) {
  // The target moves away at a steady 1 mm per step through full reach: with hard IK the knee
  // swings through its last centimetres in a few steps, with soft IK it moves steadily.
  const auto largest_knee_step = [](float softness) {
    float largest = 0.f;
    glm::vec3 last_mid{0.f};
    for (int i = 0; i <= 200; ++i) {
      const float d = 0.77f + 0.001f * float(i);  // chain 0.87 m
      const glm::vec3 target = kRoot + kDown * soft_reach_m(d, 0.87f, softness);
      const TwoBoneIkResult r =
          solve_two_bone_ik(kRoot, target, 0.45f, 0.42f, {0.f, 0.f, 1.f}, kDown);
      if (i > 0) {
        largest = std::max(largest, glm::length(r.mid_ws - last_mid));
      }
      last_mid = r.mid_ws;
    }
    return largest;
  };
  EXPECT_GT(largest_knee_step(0.f), 0.015f);    // hard: 1.9 cm for 1 mm of target
  EXPECT_LT(largest_knee_step(0.04f), 0.003f);  // soft: 1.7 mm
  std::printf("largest knee move for 1 mm of target: hard %.1f mm, soft %.1f mm\n",
              1000.0 * largest_knee_step(0.f), 1000.0 * largest_knee_step(0.04f));
}

}  // namespace
}  // namespace embody::core
