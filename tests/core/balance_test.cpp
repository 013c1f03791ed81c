#include "embody/core/balance.h"

#include <cmath>

#include <embody_test_matchers.h>

namespace embody::core {
namespace {

constexpr float kDeg = 3.14159265f / 180.f;
const glm::vec3 kForward{0.f, 0.f, -1.f};  // a user facing -Z; their left is -X

TEST(SignedAngle, ImbalanceToTheUsersLeftIsPositive) {
  EXPECT_NEAR(signed_angle_about_up(kForward, {-1.f, 0.f, 0.f}), 90.f * kDeg, 1e-5f);
  EXPECT_NEAR(signed_angle_about_up(kForward, {1.f, 0.f, 0.f}), -90.f * kDeg, 1e-5f);
}

TEST(SignedAngle, StraightBehindIsPlus180NotMinus180) {
  EXPECT_FLOAT_EQ(signed_angle_about_up(kForward, {0.f, 0.f, 1.f}), 3.14159265f);
}

TEST(SignedAngle, IgnoresHeightAndZeroVectorsGiveZero) {
  EXPECT_NEAR(signed_angle_about_up({0.f, 5.f, -1.f}, {-1.f, -3.f, -1.f}), 45.f * kDeg, 1e-5f);
  EXPECT_EQ(signed_angle_about_up(kForward, {0.f, 1.f, 0.f}), 0.f);
  EXPECT_EQ(signed_angle_about_up(glm::vec3(0.f), kForward), 0.f);
}

TEST(AngleFromUp, IsThetaOfAlgorithm1) {
  EXPECT_NEAR(angle_from_up({0.f, 1.f, 0.f}), 0.f, 1e-6f);
  EXPECT_NEAR(angle_from_up({1.f, 1.f, 0.f}), 45.f * kDeg, 1e-6f);
  EXPECT_NEAR(angle_from_up({0.f, -1.f, 0.f}), 180.f * kDeg, 1e-6f);
  EXPECT_EQ(angle_from_up(glm::vec3(0.f)), 0.f);
}

TEST(Balance, ForwardLeftQuadrantMovesTheLeftFoot) {
  EXPECT_EQ(dynamic_foot_for_phi(45.f * kDeg), Foot::left);
  EXPECT_EQ(dynamic_foot_for_phi(0.f), Foot::left);
  EXPECT_EQ(dynamic_foot_for_phi(90.f * kDeg), Foot::left);
}

TEST(Balance, ForwardRightQuadrantMovesTheRightFoot) {
  EXPECT_EQ(dynamic_foot_for_phi(-45.f * kDeg), Foot::right);
  EXPECT_EQ(dynamic_foot_for_phi(-1e-6f), Foot::right);
}

TEST(Balance, BackwardLeftQuadrantMovesTheLeftFoot) {
  EXPECT_EQ(dynamic_foot_for_phi(135.f * kDeg), Foot::left);
  EXPECT_EQ(dynamic_foot_for_phi(180.f * kDeg), Foot::left);
}

TEST(Balance, BackwardRightQuadrantMovesTheRightFoot) {
  EXPECT_EQ(dynamic_foot_for_phi(-135.f * kDeg), Foot::right);
  EXPECT_EQ(dynamic_foot_for_phi(-90.f * kDeg), Foot::right);
}

TEST(StepTarget, ReflectsTheStaticFootThroughQOnTheGround) {
  const glm::vec3 target = step_target({0.1f, 0.f, 0.f}, {0.f, 0.f, -0.2f}, 0.25f);
  EXPECT_VEC3_NEAR(target, glm::vec3(-0.1f, 0.25f, -0.4f), 1e-6f);
}

TEST(Bezier, StartsAtP0EndsAtP2AndPeaksAtHalfTheControlHeight) {
  const glm::vec3 p0{0.f, 0.f, 0.f}, p2{0.f, 0.f, -0.4f};
  const glm::vec3 p1{0.f, 0.4f, -0.2f};
  EXPECT_VEC3_NEAR(quadratic_bezier(p0, p1, p2, 0.f), p0, 1e-7f);
  EXPECT_VEC3_NEAR(quadratic_bezier(p0, p1, p2, 1.f), p2, 1e-7f);
  EXPECT_VEC3_NEAR(quadratic_bezier(p0, p1, p2, 0.5f), glm::vec3(0.f, 0.2f, -0.2f), 1e-6f);
}

TEST(SpeedModifier, IsTenTimesStepPlusTenTimesHmdSpeed) {
  EXPECT_FLOAT_EQ(step_speed_modifier(0.3f, 0.5f, 10.f, 10.f, 1.f), 8.f);
}

TEST(SpeedModifier, NeverSlowerThanOneStepPerMaxDuration) {
  EXPECT_FLOAT_EQ(step_speed_modifier(0.01f, 0.f, 10.f, 10.f, 1.f), 1.f);
  EXPECT_FLOAT_EQ(step_speed_modifier(0.f, 0.f, 10.f, 10.f, 0.5f), 2.f);
}

}  // namespace
}  // namespace embody::core
