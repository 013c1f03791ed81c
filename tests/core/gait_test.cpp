#include "embody/core/gait.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/geometric.hpp>

#include <embody_test_matchers.h>

namespace embody::core {
namespace {

constexpr float kDt = 1.f / 60.f;
constexpr float kPi = 3.14159265f;
// The user faces -Z: forward is -Z, their left is -X.
const glm::vec3 kForward{0.f, 0.f, -1.f};
const glm::vec3 kHips{0.f, 0.93f, 0.f};

GaitBody body(float stance_half_width_m = 0.1f) {
  GaitBody b;
  b.ground_y_m = 0.f;
  b.stance_half_width_m = stance_half_width_m;
  b.hip_joint_ls = {glm::vec3(0.09f, -0.05f, 0.f), glm::vec3(-0.09f, -0.05f, 0.f)};
  b.ankle_above_sole_m = {0.07f, 0.07f};
  b.leg_m = 0.85f;
  return b;
}

TrackedFrame still_frame() {
  TrackedFrame f;
  f.body_heading_ws = kForward;
  f.hmd.position_ws = {0.f, 1.63f, 0.f};
  return f;
}

// A tick's events, collected.
struct Events {
  std::array<StepEvent, kMaxStepEvents> list{};
  std::uint8_t count = 0;
  StepEventSink sink{list, count};
  int of(StepEventKind kind, Foot foot) const {
    int n = 0;
    for (int i = 0; i < count; ++i) {
      n += list[i].kind == kind && list[i].foot == foot;
    }
    return n;
  }
  void clear() { count = 0; }
};

// The balance of a body whose COM is at `com` over the gait's feet.
BalanceState balance_at(const Gait& gait, const glm::vec3& com,
                        const SolverParams& params = SolverParams::seed()) {
  return measure_balance(com, gait.cop_ws(), kForward, 0.f, params.theta_trigger_rad);
}

TEST(Gait, ResetPlantsBothFeetBesideThePelvisFacingTheHeading) {
  Gait gait;
  gait.reset(body(), kHips, kForward);
  EXPECT_EQ(gait.foot(Foot::left).state, FootState::planted);
  EXPECT_EQ(gait.foot(Foot::right).state, FootState::planted);
  EXPECT_VEC3_NEAR(gait.foot(Foot::left).position_ws, glm::vec3(-0.1f, 0.f, 0.f), 1e-6f);
  EXPECT_VEC3_NEAR(gait.foot(Foot::right).position_ws, glm::vec3(0.1f, 0.f, 0.f), 1e-6f);
  EXPECT_VEC3_NEAR(gait.foot(Foot::left).heading_ws, kForward, 1e-6f);
}

TEST(Gait, ACentreOfMassOverTheSupportStartsNoStep) {
  const SolverParams params = SolverParams::seed();
  Gait gait;
  gait.reset(body(), kHips, kForward);
  Events events;
  const BalanceState balance = balance_at(gait, {0.f, 0.9f, -0.05f});  // θ = 3°
  EXPECT_FALSE(balance.imbalanced);
  gait.decide(params, balance, still_frame(), kHips, kForward, events.sink);
  EXPECT_EQ(events.count, 0);
  EXPECT_EQ(gait.foot(Foot::left).state, FootState::planted);
  EXPECT_EQ(gait.foot(Foot::right).state, FootState::planted);
}

// Algorithms 1-3: θ = 12.5° forward, φ = 0 picks the left foot; the right foot is within 0.3 m of
// Q, so the left foot steps to the right foot reflected through Q.
TEST(Gait, ACentreOfMassOutsideTheSupportStepsTheDynamicFootToTheReflection) {
  const SolverParams params = SolverParams::seed();
  Gait gait;
  gait.reset(body(), kHips, kForward);
  Events events;
  const BalanceState balance = balance_at(gait, {0.f, 0.9f, -0.2f});
  ASSERT_TRUE(balance.imbalanced);
  gait.decide(params, balance, still_frame(), kHips, kForward, events.sink);
  EXPECT_EQ(events.of(StepEventKind::step_started, Foot::left), 1);
  EXPECT_EQ(gait.foot(Foot::left).state, FootState::stepping);
  EXPECT_EQ(gait.foot(Foot::right).state, FootState::planted);
  // 2Q - F_S = 2 (0, 0, -0.2) - (0.1, 0, 0).
  EXPECT_VEC3_NEAR(gait.foot(Foot::left).target_ws, glm::vec3(-0.1f, 0.f, -0.4f), 1e-5f);
}

TEST(Gait, NoSecondStepStartsWhileAFootIsInTheAir) {
  const SolverParams params = SolverParams::seed();
  Gait gait;
  gait.reset(body(), kHips, kForward);
  Events events;
  gait.decide(params, balance_at(gait, {0.f, 0.9f, -0.2f}), still_frame(), kHips, kForward,
              events.sink);
  ASSERT_EQ(gait.foot(Foot::left).state, FootState::stepping);
  events.clear();
  // Imbalanced to the right now: the right foot would step, but the left one is still moving.
  const BalanceState right = balance_at(gait, {0.3f, 0.9f, -0.1f});
  ASSERT_TRUE(right.imbalanced);
  gait.decide(params, right, still_frame(), kHips, kForward, events.sink);
  EXPECT_EQ(events.count, 0);
  EXPECT_EQ(gait.foot(Foot::right).state, FootState::planted);
}

// §2.4 rule 2: with no speed modifier at all (both factors 0) a step still lands within
// max_step_duration_s, exactly on its target.
TEST(Gait, AStepLandsOnItsTargetWithinTheMaxDuration) {
  SolverParams params = SolverParams::seed();
  params.step_length_factor = 0.f;
  params.hmd_speed_factor = 0.f;
  params.max_step_duration_s = 0.5f;
  Gait gait;
  gait.reset(body(), kHips, kForward);
  Events events;
  gait.decide(params, balance_at(gait, {0.f, 0.9f, -0.2f}, params), still_frame(), kHips, kForward,
              events.sink);
  ASSERT_EQ(gait.foot(Foot::left).state, FootState::stepping);
  const glm::vec3 target = gait.foot(Foot::left).target_ws;
  int ticks = 0;
  float highest = 0.f;
  while (gait.foot(Foot::left).state == FootState::stepping && ticks < 600) {
    events.clear();
    gait.advance(params, kDt, still_frame(), kHips, events.sink);
    highest = std::max(highest, gait.foot(Foot::left).position_ws.y);
    ++ticks;
  }
  EXPECT_EQ(ticks, 30);  // 0.5 s at 60 Hz
  EXPECT_EQ(events.of(StepEventKind::step_landed, Foot::left), 1);
  EXPECT_EQ(gait.foot(Foot::left).state, FootState::planted);
  EXPECT_EQ(gait.foot(Foot::left).position_ws, target);
  EXPECT_GT(highest, 0.05f);  // it was lifted on its Bézier: apex half of |P0P2| = 0.2 m
}

TEST(Gait, ATrackingLossResetsBothFeetToNeutralWithinTheResetDuration) {
  const SolverParams params = SolverParams::seed();
  Gait gait;
  gait.reset(body(), kHips, kForward);
  Events events;
  // Put the left foot somewhere else first.
  gait.decide(params, balance_at(gait, {0.f, 0.9f, -0.2f}), still_frame(), kHips, kForward,
              events.sink);
  for (int tick = 0; tick < 120 && gait.foot(Foot::left).state != FootState::planted; ++tick) {
    gait.advance(params, kDt, still_frame(), kHips, events.sink);
    events.clear();
  }
  ASSERT_GT(glm::length(gait.foot(Foot::left).position_ws - glm::vec3(-0.1f, 0.f, 0.f)), 0.3f);

  TrackedFrame lost = still_frame();
  lost.lost = true;
  events.clear();
  gait.advance(params, kDt, lost, kHips, events.sink);
  EXPECT_EQ(events.of(StepEventKind::reset_started, Foot::left), 1);
  EXPECT_EQ(events.of(StepEventKind::reset_started, Foot::right), 1);
  EXPECT_EQ(gait.foot(Foot::left).state, FootState::resetting);
  EXPECT_EQ(gait.foot(Foot::right).state, FootState::resetting);
  int ended = 0;
  int ticks = 0;
  while (ended < 2 && ticks < 120) {
    events.clear();
    gait.advance(params, kDt, still_frame(), kHips, events.sink);
    ended += events.of(StepEventKind::reset_ended, Foot::left) +
             events.of(StepEventKind::reset_ended, Foot::right);
    ++ticks;
  }
  EXPECT_EQ(ended, 2);
  EXPECT_EQ(ticks, 30);  // reset_duration_s = 0.5 s
  EXPECT_VEC3_NEAR(gait.foot(Foot::left).position_ws, glm::vec3(-0.1f, 0.f, 0.f), 1e-6f);
  EXPECT_VEC3_NEAR(gait.foot(Foot::right).position_ws, glm::vec3(0.1f, 0.f, 0.f), 1e-6f);
}

// Algorithm 2 lines 12-17: both feet 0.5 m or more from COP reset instead of stepping.
TEST(Gait, FeetFarFromTheCentreOfPressureBothReset) {
  const SolverParams params = SolverParams::seed();
  Gait gait;
  gait.reset(body(0.6f), kHips, kForward);  // feet 1.2 m apart: each 0.6 m from COP
  Events events;
  const BalanceState balance = balance_at(gait, {0.f, 0.9f, -0.3f});
  ASSERT_TRUE(balance.imbalanced);
  gait.decide(params, balance, still_frame(), kHips, kForward, events.sink);
  EXPECT_EQ(gait.foot(Foot::left).state, FootState::resetting);
  EXPECT_EQ(gait.foot(Foot::right).state, FootState::resetting);
  EXPECT_EQ(events.of(StepEventKind::step_started, Foot::left), 0);
}

// The predictive gait, with only its distance trigger (no head bob, no hand swing).
SolverParams distance_gait() {
  SolverParams params = SolverParams::embody();
  params.gait_bob_min_m = 0.f;
  params.gait_hand_swing_min_m = 0.f;
  return params;
}

TrackedFrame walking_frame(float speed_mps) {
  TrackedFrame f = still_frame();
  f.hmd_velocity_ws = kForward * speed_mps;
  f.hmd_speed_mps = speed_mps;
  return f;
}

TEST(Gait, PredictiveFeetLeftBehindByTheWalkingPelvisStepAndLandAfterTheStepDuration) {
  const SolverParams params = distance_gait();
  Gait gait;
  gait.reset(body(), kHips, kForward);
  Events events;
  const TrackedFrame frame = walking_frame(1.2f);
  // The pelvis 0.2 m ahead of the feet: within the trigger (0.33 m), no step ...
  gait.decide(params, BalanceState{}, frame, kHips + kForward * 0.2f, kForward, events.sink);
  EXPECT_EQ(events.count, 0);
  // ... 0.45 m ahead: a step, of the left foot (the right one stepped last at calibration).
  const glm::vec3 hips = kHips + kForward * 0.45f;
  gait.decide(params, BalanceState{}, frame, hips, kForward, events.sink);
  ASSERT_EQ(events.of(StepEventKind::step_started, Foot::left), 1);
  // It lands ahead of its spot beside the pelvis: the body walks on meanwhile.
  EXPECT_LT(gait.foot(Foot::left).target_ws.z, hips.z);
  int ticks = 0;
  while (gait.foot(Foot::left).state == FootState::stepping && ticks < 120) {
    gait.advance(params, kDt, frame, hips, events.sink);
    ++ticks;
  }
  EXPECT_NEAR(float(ticks) * kDt, params.gait_step_duration_s, kDt);
}

TEST(Gait, PredictiveStepsAlternateFeet) {
  const SolverParams params = distance_gait();
  Gait gait;
  gait.reset(body(), kHips, kForward);
  const TrackedFrame frame = walking_frame(1.2f);
  std::vector<Foot> order;
  glm::vec3 hips = kHips;
  for (int tick = 0; tick < 300; ++tick) {
    hips += frame.hmd_velocity_ws * kDt;
    Events events;
    gait.advance(params, kDt, frame, hips, events.sink);
    gait.decide(params, BalanceState{}, frame, hips, kForward, events.sink);
    for (int i = 0; i < events.count; ++i) {
      if (events.list[i].kind == StepEventKind::step_started) {
        order.push_back(events.list[i].foot);
      }
    }
  }
  ASSERT_GE(order.size(), 6u);  // 5 s at 1.2 m/s
  for (std::size_t i = 1; i < order.size(); ++i) {
    EXPECT_NE(order[i], order[i - 1]) << "step " << i;
  }
}

TEST(Gait, ThePelvisHeadingMixesTheFeetsOnlyWithTheTrunkTwist) {
  Gait gait;
  const glm::vec3 feet_heading = glm::normalize(glm::vec3(1.f, 0.f, -1.f));
  gait.reset(body(), kHips, feet_heading);
  SolverParams params = SolverParams::seed();
  EXPECT_VEC3_NEAR(gait.pelvis_heading_ws(params, kForward), kForward, 1e-6f);
  params.hips_yaw_feet_weight = 0.5f;
  const glm::vec3 mixed = gait.pelvis_heading_ws(params, kForward);
  EXPECT_NEAR(glm::length(mixed), 1.f, 1e-5f);
  // Half-way between -Z and the feet's 45° to the right: 22.5°.
  EXPECT_NEAR(std::atan2(mixed.x, -mixed.z), kPi / 8.f, 1e-3f);
}

// --- Gait timing --------------------------------------------------------------------------------

TEST(ExtremeDetector, AMaximumIsConfirmedOnceTheSignalFallsTheHysteresisBelowIt) {
  ExtremeDetector detector;
  for (float sample : {0.f, 1.f, 2.f, 1.8f}) {
    EXPECT_FALSE(detector.update(sample, 0.1f, 0.5f).found);
  }
  const ExtremeDetector::Confirmed confirmed = detector.update(1.4f, 0.1f, 0.5f);
  ASSERT_TRUE(confirmed.found);
  EXPECT_TRUE(confirmed.maximum);
  EXPECT_FLOAT_EQ(confirmed.value, 2.f);
  EXPECT_NEAR(confirmed.age_s, 0.2f, 1e-6f);  // two samples ago
  EXPECT_FALSE(detector.seeking_max);         // a minimum next
}

// A walking head bobbing 2 cm with a 0.5 s step period, its lowest points at t = 0.25 + k 0.5 s.
TrackedFrame bobbing_frame(float t, float speed_mps) {
  TrackedFrame f = walking_frame(speed_mps);
  f.hmd.position_ws.y = 1.63f + 0.01f * std::cos(2.f * kPi * t / 0.5f);
  return f;
}

TEST(HeadBob, AWalkingHeadsMinimumMakesAStepDueTheDelayLaterAndMeasuresThePeriod) {
  const SolverParams params = SolverParams::embody();
  HeadBob bob;
  std::vector<float> due_at;
  for (int tick = 0; tick < 180; ++tick) {
    const float t = float(tick) * kDt;
    const bool was_due = bob.step_due();
    bob.update(params, kDt, bobbing_frame(t, 1.2f), tick == 0);
    if (bob.step_due() && !was_due) {
      due_at.push_back(t);
    }
  }
  ASSERT_GE(due_at.size(), 4u);
  for (std::size_t i = 0; i < due_at.size(); ++i) {
    // The minimum (k 0.5 + 0.25 s), the low-pass' lag (about its 0.05 s), then the delay.
    const float since_minimum = std::fmod(due_at[i] - 0.25f + 1.f, 0.5f);
    EXPECT_GE(since_minimum, params.gait_bob_delay_s) << i;
    EXPECT_LE(since_minimum, params.gait_bob_delay_s + 0.1f) << i;
  }
  EXPECT_NEAR(bob.period_s(), 0.5f, 2.f * kDt);
  EXPECT_TRUE(bob.recent());
}

TEST(HeadBob, AStandingHeadsNodsTimeNoStep) {
  const SolverParams params = SolverParams::embody();
  HeadBob bob;
  for (int tick = 0; tick < 180; ++tick) {
    bob.update(params, kDt, bobbing_frame(float(tick) * kDt, 0.f), tick == 0);
    EXPECT_FALSE(bob.step_due()) << tick;
  }
  EXPECT_FALSE(bob.recent());
}

// Walking hands swinging ±15 cm against each other with a 1.1 s stride: a beat every 0.55 s.
TrackedFrame swinging_frame(float t) {
  TrackedFrame f = walking_frame(1.2f);
  const float a = 0.15f * std::sin(2.f * kPi * t / 1.1f);  // > 0: the left hand back (+Z)
  f.wrist_ws = {glm::vec3(-0.2f, 0.9f, a), glm::vec3(0.2f, 0.9f, -a)};
  return f;
}

TEST(HandSwing, EachSwingExtremeIsABeatNamingTheFootOppositeTheForwardHand) {
  const SolverParams params = SolverParams::embody();
  HandSwing hands;
  int beats = 0;
  for (int tick = 0; tick < 300; ++tick) {
    const float t = float(tick) * kDt;
    hands.update(params, kDt, swinging_frame(t), tick == 0);
    if (!hands.beat()) {
      continue;
    }
    ++beats;
    if (beats > 1) {
      EXPECT_NEAR(hands.beat_interval_s(), 0.55f, 2.f * kDt) << "beat " << beats;
    }
    // Which hand was forward at the extreme: the left (a < 0) lands the right foot.
    const float at = t - hands.since_extreme_s();
    const bool left_forward = std::sin(2.f * kPi * at / 1.1f) < 0.f;
    EXPECT_EQ(hands.landing_foot(), left_forward ? 1 : 0) << "beat " << beats;
  }
  EXPECT_GE(beats, 7);  // 5 s of 0.55 s beats, the first after the first extreme
}

TEST(HandSwing, AnUntrackedControllerGivesNoBeat) {
  const SolverParams params = SolverParams::embody();
  HandSwing hands;
  for (int tick = 0; tick < 300; ++tick) {
    TrackedFrame frame = swinging_frame(float(tick) * kDt);
    frame.valid_mask = kHmdValid | kRightValid;
    hands.update(params, kDt, frame, tick == 0);
    EXPECT_FALSE(hands.beat()) << tick;
  }
}

}  // namespace
}  // namespace embody::core
