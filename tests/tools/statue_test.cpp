#include "embody/eval/statue.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace embody::eval {
namespace {

constexpr double kPi = std::numbers::pi;

glm::dquat yaw(double rad) {
  return glm::angleAxis(rad, glm::dvec3(0.0, 1.0, 0.0));
}

// A capture whose body never moves while its HMD walks 1 m along +X, turns 90 degrees left and
// drops 20 cm over 60 ticks: the statue must follow the HMD, not the body.
Capture walking_hmd() {
  Capture c;
  c.tick_hz = 60.0;
  JointPositions body;
  for (std::size_t j = 0; j < kJointCount; ++j) {
    body[j] = glm::dvec3(0.01 * static_cast<double>(j), 0.05 * static_cast<double>(j), 0.0);
  }
  body[kLeftToe] = {0.1, 0.02, -0.15};  // ahead of the body (it faces -Z)
  body[kHead] = {0.0, 1.6, 0.0};
  for (std::size_t t = 0; t < 60; ++t) {
    const double s = static_cast<double>(t) / 59.0;
    c.joints.push_back(body);
    TrackedTick tick;
    tick.t_s = static_cast<double>(t) / c.tick_hz;
    tick.hmd.position = {s, 1.7 - 0.2 * s, -0.1};
    tick.hmd.rotation = yaw(0.5 * kPi * s);
    c.tracking.push_back(tick);
  }
  return c;
}

TEST(Statue, HeadingIsTheHmdsYawAndHoldsWhenLookingStraightDown) {
  EXPECT_NEAR(hmd_heading_rad(glm::dquat(1.0, 0.0, 0.0, 0.0), 1.0), 0.0, 1e-12);
  EXPECT_NEAR(hmd_heading_rad(yaw(0.5 * kPi), 0.0), 0.5 * kPi, 1e-12);
  // Pitched 30 degrees down: the same heading.
  const glm::dquat down30 = yaw(-0.25 * kPi) * glm::angleAxis(-kPi / 6.0, glm::dvec3(1, 0, 0));
  EXPECT_NEAR(hmd_heading_rad(down30, 0.0), -0.25 * kPi, 1e-12);
  const glm::dquat straight_down = glm::angleAxis(-0.5 * kPi, glm::dvec3(1, 0, 0));
  EXPECT_DOUBLE_EQ(hmd_heading_rad(straight_down, 0.7), 0.7);
}

TEST(Statue, IsTheFirstTickCarriedByTheHmdWithItsFeetOnTheFloor) {
  const Capture c = walking_hmd();
  const std::vector<JointPositions> s = statue_capture(c);
  ASSERT_EQ(s.size(), c.joints.size());
  for (std::size_t j = 0; j < kJointCount; ++j) {
    EXPECT_NEAR(glm::length(s.front()[j] - c.joints.front()[j]), 0.0, 1e-12) << j;
  }
  // Last tick: turned 90 degrees left about the HMD, which is now at (1, 1.5, -0.1). The left toe
  // was 0.1 m right of and 0.05 m ahead of the HMD; now "ahead" is -X and "right" is -Z.
  const JointPositions& last = s.back();
  EXPECT_NEAR(last[kLeftToe].x, 1.0 - 0.05, 1e-9);
  EXPECT_NEAR(last[kLeftToe].z, -0.1 - 0.1, 1e-9);
  EXPECT_NEAR(last[kLeftToe].y, 0.02, 1e-12);   // lower body: the first tick's height
  EXPECT_NEAR(last[kHead].y, 1.6 - 0.2, 1e-9);  // upper body: rides with the HMD
  // Rigid: distances within the lower body are the first tick's.
  EXPECT_NEAR(glm::length(last[kLeftToe] - last[kRightAnkle]),
              glm::length(c.joints.front()[kLeftToe] - c.joints.front()[kRightAnkle]), 1e-9);
}

TEST(Statue, IsEmptyForACaptureWithoutTicks) {
  EXPECT_TRUE(statue_capture(Capture{}).empty());
}

}  // namespace
}  // namespace embody::eval
