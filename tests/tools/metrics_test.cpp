#include "embody/eval/metrics.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace embody::eval {
namespace {

constexpr double kHz = 60.0;

// A synthetic walk along +Z at 1 m/s: each foot alternates 0.5 s of stance with 0.5 s of swing
// (raised 10 cm at mid-swing), feet 0.2 m apart; everything else rides with the pelvis.
std::vector<JointPositions> walk(std::size_t ticks, double width_m = 0.2) {
  std::vector<JointPositions> body(ticks);
  for (std::size_t t = 0; t < ticks; ++t) {
    const double time = static_cast<double>(t) / kHz;
    JointPositions& p = body[t];
    const double z = time;
    for (std::size_t j = 0; j < kJointCount; ++j) {
      p[j] = glm::dvec3(0.0, 1.0 + 0.02 * static_cast<double>(j), z);
    }
    p[kLeftHip] = {0.1, 0.9, z};
    p[kRightHip] = {-0.1, 0.9, z};
    for (int foot = 0; foot < 2; ++foot) {
      // Cycle of 1 s; the right foot is half a cycle behind the left one.
      const double phase = std::fmod(time + (foot == 0 ? 0.0 : 0.5), 1.0);
      const double cycle_start = time - phase;
      double foot_z, height;
      if (phase < 0.5) {  // stance: the foot stays where it landed
        foot_z = cycle_start;
        height = 0.0;
      } else {  // swing: 1 m forward in 0.5 s
        const double s = (phase - 0.5) / 0.5;
        foot_z = cycle_start + s;
        height = 0.1 * std::sin(std::numbers::pi * s);
      }
      const double x = (foot == 0 ? 0.5 : -0.5) * width_m;
      p[foot == 0 ? kLeftAnkle : kRightAnkle] = {x, 0.08 + height, foot_z};
      p[foot == 0 ? kLeftToe : kRightToe] = {x, 0.02 + height, foot_z + 0.12};
    }
  }
  return body;
}

TEST(Metrics, AreZeroForAPerfectSolve) {
  const auto body = walk(300);
  const ClipMetrics m = compute_metrics(body, body, kHz);
  EXPECT_EQ(m.ticks, 300u);
  EXPECT_DOUBLE_EQ(m.mpjpe_all_cm, 0.0);
  EXPECT_DOUBLE_EQ(m.mpjve_cm_s, 0.0);
  EXPECT_DOUBLE_EQ(m.jitter_solved_m_s3, m.jitter_captured_m_s3);
  EXPECT_DOUBLE_EQ(m.contact_f1, 1.0);
  EXPECT_EQ(m.steps_solved, m.steps_captured);
  EXPECT_EQ(m.steps_matched, m.steps_captured);
  EXPECT_DOUBLE_EQ(m.step_latency_ms, 0.0);
  EXPECT_NEAR(m.stance_width_solved_cm, 20.0, 1e-9);
  EXPECT_NEAR(m.foot_skate_cm_s, 0.0, 1e-9);
}

TEST(Metrics, ContactsFollowStanceAndStepsAreCounted) {
  const auto body = walk(300);  // 5 s: the left foot swings at 0.5-1, 1.5-2, ... s
  const FootContacts c = detect_contacts(body, kHz);
  EXPECT_TRUE(c[0][15]);   // 0.25 s: left stance
  EXPECT_FALSE(c[0][45]);  // 0.75 s: left mid-swing
  EXPECT_FALSE(c[1][15]);  // right mid-swing
  EXPECT_TRUE(c[1][45]);
  const auto steps = find_steps(body, c);
  // Left swings start at 0.5, 1.5, 2.5, 3.5 and 4.5 s (the last one never lands); right swings at
  // 1, 2, 3, 4 s (the one at 0 s has no lift-off in the clip).
  EXPECT_EQ(steps.size(), 8u);
  for (const Step& s : steps) {
    EXPECT_NEAR(s.length_m, 1.0, 0.05);
  }
}

TEST(Metrics, AConstantOffsetIsTheMpjpeAndNoVelocityError) {
  const auto body = walk(120);
  auto shifted = body;
  for (auto& p : shifted) {
    for (auto& j : p) {
      j += glm::dvec3(0.0, 0.0, 0.1);
    }
  }
  const ClipMetrics m = compute_metrics(body, shifted, kHz);
  EXPECT_NEAR(m.mpjpe_all_cm, 10.0, 1e-9);
  EXPECT_NEAR(m.mpjpe_upper_cm, 10.0, 1e-9);
  EXPECT_NEAR(m.mpjpe_lower_cm, 10.0, 1e-9);
  EXPECT_NEAR(m.mpjpe_feet_cm, 10.0, 1e-9);
  EXPECT_NEAR(m.mpjve_cm_s, 0.0, 1e-6);
}

TEST(Metrics, OnlyTheFeetCountInTheFeetError) {
  const auto body = walk(60);
  auto moved = body;
  for (auto& p : moved) {
    p[kLeftToe].x += 0.04;
  }
  const ClipMetrics m = compute_metrics(body, moved, kHz);
  EXPECT_NEAR(m.mpjpe_feet_cm, 1.0, 1e-9);  // 4 cm on one of 4 foot joints
  EXPECT_NEAR(m.mpjpe_lower_cm, 4.0 / 9.0, 1e-9);
  EXPECT_NEAR(m.mpjpe_upper_cm, 0.0, 1e-12);
  EXPECT_NEAR(m.mpjpe_all_cm, 4.0 / 19.0, 1e-9);
}

TEST(Metrics, JitterIsTheThirdDifferenceTimesFpsCubed) {
  // p = t^3 on every joint: the third derivative is 6 m/s^3 everywhere.
  std::vector<JointPositions> body(30);
  for (std::size_t t = 0; t < body.size(); ++t) {
    const double s = static_cast<double>(t) / kHz;
    body[t].fill(glm::dvec3(s * s * s, 0.0, 0.0));
  }
  EXPECT_NEAR(jitter_m_s3(body, kHz), 6.0, 1e-6);
}

TEST(Metrics, ALateSolverHasThatStepLatency) {
  const auto body = walk(300);
  std::vector<JointPositions> late(body.size());
  const std::size_t delay = 6;  // 100 ms
  for (std::size_t t = 0; t < body.size(); ++t) {
    late[t] = body[t < delay ? 0 : t - delay];
  }
  const ClipMetrics m = compute_metrics(body, late, kHz);
  EXPECT_NEAR(m.step_latency_ms, 100.0, 1e-6);
  EXPECT_GT(m.mpjpe_all_cm, 5.0);
}

TEST(Metrics, ASlidingPlantedFootIsSkating) {
  const auto body = walk(300);
  auto sliding = body;
  for (std::size_t t = 0; t < sliding.size(); ++t) {
    // Both solved feet drift sideways at 0.12 m/s the whole time.
    const double dx = 0.12 * static_cast<double>(t) / kHz;
    for (std::size_t j : {kLeftAnkle, kLeftToe, kRightAnkle, kRightToe}) {
      sliding[t][j].x += dx;
    }
  }
  const ClipMetrics m = compute_metrics(body, sliding, kHz);
  EXPECT_NEAR(m.foot_skate_cm_s, 12.0, 0.5);
  EXPECT_NEAR(m.foot_skate_captured_cm_s, 0.0, 0.5);
}

TEST(Metrics, SunkenAndRaisedFeetArePenetrationAndFloat) {
  const auto body = walk(300);
  auto wrong = body;
  for (std::size_t t = 60; t < wrong.size(); ++t) {  // after the first second (the reference)
    for (std::size_t j : {kLeftAnkle, kLeftToe}) {
      wrong[t][j].y -= 0.03;
    }
    for (std::size_t j : {kRightAnkle, kRightToe}) {
      wrong[t][j].y += 0.05;
    }
  }
  const ClipMetrics m = compute_metrics(body, wrong, kHz);
  EXPECT_NEAR(m.penetration_max_cm, 3.0, 1e-6);
  EXPECT_GT(m.penetration_mean_cm, 0.4);  // the left foot is down half the time
  EXPECT_GT(m.float_cm, 1.0);
}

TEST(Metrics, StanceWidthIsLateralToTheHips) {
  const ClipMetrics m = compute_metrics(walk(300, 0.2), walk(300, 0.5), kHz);
  EXPECT_NEAR(m.stance_width_captured_cm, 20.0, 1e-9);
  EXPECT_NEAR(m.stance_width_solved_cm, 50.0, 1e-9);
}

TEST(Metrics, MeansAverageTheClipsAndSumTheSteps) {
  ClipMetrics a, b;
  a.mpjpe_all_cm = 2.0;
  b.mpjpe_all_cm = 4.0;
  a.steps_captured = 3;
  b.steps_captured = 4;
  a.steps_matched = 1;
  a.step_latency_ms = 100.0;
  b.steps_matched = 3;
  b.step_latency_ms = 200.0;
  const ClipMetrics m = mean_metrics({a, b});
  EXPECT_DOUBLE_EQ(m.mpjpe_all_cm, 3.0);
  EXPECT_EQ(m.steps_captured, 7u);
  EXPECT_DOUBLE_EQ(m.step_latency_ms, 175.0);
}

}  // namespace
}  // namespace embody::eval
