#include "embody/eval/metrics.h"

#include <cmath>
#include <functional>
#include <numbers>

#include <gtest/gtest.h>

namespace embody::eval {
namespace {

constexpr double kHz = 60.0;

// A synthetic walk along +Z at 1 m/s: each foot alternates half a cycle of stance with half a
// cycle of swing (raised 10 cm at mid-swing), feet 0.2 m apart; everything else rides with the
// pelvis. The default cycle (1 s) is 120 steps a minute.
std::vector<JointPositions> walk(std::size_t ticks, double width_m = 0.2, double cycle_s = 1.0) {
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
      // The right foot is half a cycle behind the left one.
      const double phase =
          std::fmod(time / cycle_s + (foot == 0 ? 0.0 : 0.5), 1.0);  // 0..1 of a cycle
      const double cycle_start = time - phase * cycle_s;
      double foot_z, height;
      if (phase < 0.5) {  // stance: the foot stays where it landed
        foot_z = cycle_start;
        height = 0.0;
      } else {  // swing: one cycle's travel forward in half a cycle
        const double s = (phase - 0.5) / 0.5;
        foot_z = cycle_start + s * cycle_s;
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
  EXPECT_NEAR(m.skate_at_captured_contact_cm_s, 0.0, 1e-9);
  EXPECT_NEAR(m.foot_slide_solved_cm_s, m.foot_slide_captured_cm_s, 1e-9);
  EXPECT_DOUBLE_EQ(m.cadence_error_spm, 0.0);
  EXPECT_EQ(m.touchdowns_matched, m.steps_captured);
  EXPECT_DOUBLE_EQ(m.touchdown_error_ms, 0.0);
}

TEST(Metrics, ContactsFollowStanceAndStepsAreCounted) {
  const auto body = walk(300);  // 5 s: the left foot swings at 0.5-1, 1.5-2, ... s
  const FootContacts c = detect_contacts(body, kHz, MetricOptions{});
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
  EXPECT_NEAR(m.skate_at_captured_contact_cm_s, 12.0, 0.5);
  EXPECT_NEAR(m.captured_speed_at_contact_cm_s, 0.0, 0.5);
}

// Two feet on their own tracks, everything else still: the left foot's toe at `left_toe_y(t)`
// (the ankle 6 cm above it) sliding along +X at `left_speed`; the right foot 30 cm up, swinging
// along +Z at 3 m/s.
std::vector<JointPositions> feet(std::size_t ticks, double left_speed_mps,
                                 const std::function<double(std::size_t)>& left_toe_y) {
  std::vector<JointPositions> body(ticks);
  for (std::size_t t = 0; t < ticks; ++t) {
    const double time = static_cast<double>(t) / kHz;
    JointPositions& p = body[t];
    p.fill(glm::dvec3(0.0, 1.2, 0.0));
    p[kLeftHip] = {0.1, 0.9, 0.0};
    p[kRightHip] = {-0.1, 0.9, 0.0};
    const double x = left_speed_mps * time;
    p[kLeftToe] = {x, left_toe_y(t), 0.12};
    p[kLeftAnkle] = {x, left_toe_y(t) + 0.06, 0.0};
    p[kRightAnkle] = {-0.1, 0.36, 3.0 * time};
    p[kRightToe] = {-0.1, 0.30, 3.0 * time + 0.12};
  }
  return body;
}

TEST(Metrics, OnTheFloorIsTheLowerJointNearTheFloorAndDropsSkims) {
  // Toe on the floor (2 cm) for 1 s, up 20 cm, a 3-tick skim at 3 cm (shorter than 0.1 s), up
  // again, and back down for good at tick 120.
  const auto body = feet(180, 0.0, [](std::size_t t) {
    if (t < 60 || t >= 120) {
      return 0.02;
    }
    return t >= 90 && t < 93 ? 0.03 : 0.2;
  });
  const FootContacts f = detect_on_floor(body, kHz);
  EXPECT_TRUE(f[0][0]);
  EXPECT_TRUE(f[0][59]);
  EXPECT_FALSE(f[0][60]);
  EXPECT_FALSE(f[0][91]);  // the skim
  EXPECT_TRUE(f[0][120]);
  EXPECT_FALSE(f[1][10]);  // the swinging foot is 30 cm up
  // The ankle counts too: a heel strike with the toe still 10 cm up is on the floor.
  auto heel = body;
  heel[30][kLeftToe].y = 0.10;
  heel[30][kLeftAnkle].y = 0.04;
  EXPECT_TRUE(detect_on_floor(heel, kHz)[0][30]);
}

TEST(Metrics, FootSlideIsTheSpeedOfAFootOnTheFloorNotOfOneInTheAir) {
  const auto planted = feet(120, 0.0, [](std::size_t) { return 0.02; });
  const auto sliding = feet(120, 0.3, [](std::size_t) { return 0.02; });
  const ClipMetrics m = compute_metrics(planted, sliding, kHz);
  // Only the left foot is on the floor (half the foot-ticks); the right one's 3 m/s is a swing.
  EXPECT_NEAR(m.foot_slide_solved_cm_s, 30.0, 1e-6);
  EXPECT_NEAR(m.foot_slide_captured_cm_s, 0.0, 1e-9);
  EXPECT_NEAR(m.floor_share_solved, 0.5, 1e-9);
  EXPECT_NEAR(m.floor_share_captured, 0.5, 1e-9);
  // The same slide 6 cm up is not on the floor: it floats, and is no foot slide.
  const auto floating = feet(120, 0.3, [](std::size_t) { return 0.06; });
  const ClipMetrics up = compute_metrics(planted, floating, kHz);
  EXPECT_DOUBLE_EQ(up.foot_slide_solved_cm_s, 0.0);
  EXPECT_DOUBLE_EQ(up.floor_share_solved, 0.0);
}

TEST(Metrics, FootSlideFollowsTheToeWhenTheHeelRises) {
  // The toe stays put while the ankle lifts and swings forward over it (push-off): no slide.
  auto body = feet(60, 0.0, [](std::size_t) { return 0.01; });
  for (std::size_t t = 0; t < body.size(); ++t) {
    const double s = static_cast<double>(t) / static_cast<double>(body.size());
    body[t][kLeftAnkle] = {0.0, 0.07 + 0.05 * s, 0.12 * s};
  }
  EXPECT_NEAR(foot_slide_m_s(body, detect_on_floor(body, kHz), kHz), 0.0, 1e-12);
}

TEST(Metrics, CadenceCountsStepsPerMinuteAndTimesTheTouchDowns) {
  const auto body = walk(600);  // 10 s, a step every 0.5 s
  const ClipMetrics same = compute_metrics(body, body, kHz);
  // Left swings start at 0.5, 1.5, ... 9.5 s (the last never lands), right at 1, 2, ... 9 s:
  // 18 steps in 10 s.
  EXPECT_NEAR(same.cadence_captured_spm, 108.0, 1e-9);
  EXPECT_DOUBLE_EQ(same.cadence_solved_spm, same.cadence_captured_spm);
  // Twice as many steps: the cadence error is the difference.
  const ClipMetrics fast = compute_metrics(body, walk(600, 0.2, 0.5), kHz);
  EXPECT_GT(fast.cadence_solved_spm, 1.9 * fast.cadence_captured_spm);
  EXPECT_NEAR(fast.cadence_error_spm, fast.cadence_solved_spm - fast.cadence_captured_spm, 1e-9);
  // Landing 100 ms early (the solved walk is the captured one 6 ticks ahead): same cadence,
  // 100 ms touch-down error on every matched step.
  const std::vector<JointPositions> captured(body.begin() + 6, body.end());
  const std::vector<JointPositions> early(body.begin(), body.end() - 6);
  const ClipMetrics m = compute_metrics(captured, early, kHz);
  EXPECT_EQ(m.steps_solved, m.steps_captured);
  EXPECT_DOUBLE_EQ(m.cadence_error_spm, 0.0);
  EXPECT_EQ(m.touchdowns_matched, m.steps_captured);
  EXPECT_NEAR(m.touchdown_error_ms, 100.0, 1e-6);
  // A body that never steps has no matched touch-downs and the whole cadence as its error.
  std::vector<JointPositions> still(body.size(), body.front());
  const ClipMetrics s = compute_metrics(body, still, kHz);
  EXPECT_EQ(s.touchdowns_matched, 0u);
  EXPECT_NEAR(s.cadence_error_spm, 108.0, 1e-9);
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
  a.touchdowns_matched = 3;
  a.touchdown_error_ms = 40.0;
  b.touchdowns_matched = 1;
  b.touchdown_error_ms = 80.0;
  a.foot_slide_solved_cm_s = 10.0;
  b.foot_slide_solved_cm_s = 30.0;
  a.cadence_error_spm = 6.0;
  const ClipMetrics m = mean_metrics({a, b});
  EXPECT_DOUBLE_EQ(m.mpjpe_all_cm, 3.0);
  EXPECT_EQ(m.steps_captured, 7u);
  EXPECT_DOUBLE_EQ(m.step_latency_ms, 175.0);
  EXPECT_DOUBLE_EQ(m.touchdown_error_ms, 50.0);
  EXPECT_EQ(m.touchdowns_matched, 4u);
  EXPECT_DOUBLE_EQ(m.foot_slide_solved_cm_s, 20.0);
  EXPECT_DOUBLE_EQ(m.cadence_error_spm, 3.0);
}

}  // namespace
}  // namespace embody::eval
