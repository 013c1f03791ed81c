#include "embody/core/body_solver.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <random>
#include <span>
#include <tuple>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include <embody_test_matchers.h>

#include "core_test_util.h"

namespace embody::core {
namespace {

using test::fnv1a;
using test::standing_input;
constexpr float kDt = 1.f / 60.f;

BodySolver calibrated_solver(const SolverParams& params = SolverParams::seed()) {
  BodySolver solver;
  EXPECT_EQ(solver.calibrate(BodyProfile::average_male(), params, standing_input()),
            CalibrationError::ok);
  return solver;
}

// This tick's step events, and how many of them are of one kind.
std::span<const StepEvent> events_of(const SolveOutput& out) {
  return {out.events.data(), out.event_count};
}
int count_events(const SolveOutput& out, StepEventKind kind) {
  int n = 0;
  for (const StepEvent& event : events_of(out)) {
    n += event.kind == kind;
  }
  return n;
}

// Half a second of standing still where the solver was calibrated: the trunk spring settles.
void stand(BodySolver& solver, SolveOutput& out) {
  for (int tick = 0; tick < 30; ++tick) {
    ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
  }
}

// Leans the HMD slowly (0.3 m/s) towards `direction` (world, horizontal) until the first
// step_started event; returns its foot, or nothing if no step started within 2 s. Slowly, so the
// step starts just past θ = 10° with F_S near Q (Algorithm 2 then moves F_D, not F_S).
std::optional<Foot> first_stepping_foot(const glm::vec3& direction) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  const glm::vec3 unit = glm::normalize(direction);
  for (int tick = 0; tick < 120; ++tick) {
    const glm::vec3 offset = unit * (0.3f * kDt * float(tick));
    const TrackingInput in = standing_input(offset.x, offset.z);
    EXPECT_EQ(solver.step(kDt, in, out), InputError::ok);
    for (const StepEvent& event : events_of(out)) {
      if (event.kind == StepEventKind::step_started) {
        return event.foot;
      }
    }
  }
  return std::nullopt;
}

// The user faces -Z: forward is -Z, their left is -X.
TEST(Balance, LeftFootStepsWhenImbalanceIsForwardLeft) {
  EXPECT_EQ(first_stepping_foot({-0.2f, 0.f, -0.2f}), Foot::left);
}
TEST(Balance, RightFootStepsWhenImbalanceIsForwardRight) {
  EXPECT_EQ(first_stepping_foot({0.2f, 0.f, -0.2f}), Foot::right);
}
TEST(Balance, LeftFootStepsWhenImbalanceIsBackwardLeft) {
  EXPECT_EQ(first_stepping_foot({-0.2f, 0.f, 0.3f}), Foot::left);
}
TEST(Balance, RightFootStepsWhenImbalanceIsBackwardRight) {
  EXPECT_EQ(first_stepping_foot({0.2f, 0.f, 0.3f}), Foot::right);
}

TEST(Balance, NoStepWhileStandingStill) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  for (int tick = 0; tick < 600; ++tick) {
    ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
    ASSERT_EQ(out.event_count, 0);
  }
  EXPECT_LT(out.theta_rad, 0.05f);
}

TEST(Step, EndsWithinOneSecondExactlyAtItsTarget) {
  SolverParams params = SolverParams::seed();
  params.step_length_factor = 0.1f;  // a slow step: the 1 s limit decides when it lands
  params.hmd_speed_factor = 0.f;
  BodySolver solver = calibrated_solver(params);
  SolveOutput out;
  const TrackingInput in = standing_input(0.f, -0.25f);
  int start_tick = -1;
  glm::vec3 target{0.f};
  Foot foot = Foot::left;
  for (int tick = 0; tick < 300; ++tick) {
    ASSERT_EQ(solver.step(kDt, in, out), InputError::ok);
    for (int e = 0; e < out.event_count; ++e) {
      const StepEvent& ev = out.events[e];
      if (ev.kind == StepEventKind::step_started && start_tick < 0) {
        start_tick = tick;
        target = ev.target_ws;
        foot = ev.foot;
      } else if (ev.kind == StepEventKind::step_landed && start_tick >= 0) {
        EXPECT_EQ(ev.foot, foot);
        EXPECT_LE(float(tick - start_tick) * kDt, 1.f + 1e-4f);
        EXPECT_GE(float(tick - start_tick) * kDt, 1.f - kDt);  // and it really was slow
        EXPECT_EQ(ev.position_ws, target);
        EXPECT_EQ(out.feet[int(foot)].position_ws, target);
        EXPECT_EQ(out.feet[int(foot)].state, FootState::planted);
        return;
      }
    }
    if (start_tick >= 0 && tick > start_tick) {
      const FootOutput& f = out.feet[int(foot)];
      EXPECT_EQ(f.state, FootState::stepping);
      EXPECT_GE(f.position_ws.y, 0.f);  // raised between P0 and P2
    }
  }
  FAIL() << "no step landed";
}

TEST(Step, IsRaisedInTheMiddle) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  float max_height = 0.f;
  for (int tick = 0; tick < 120; ++tick) {
    ASSERT_EQ(solver.step(kDt, standing_input(0.f, -0.3f), out), InputError::ok);
    for (const FootOutput& f : out.feet) {
      max_height = std::max(max_height, f.position_ws.y);
    }
  }
  EXPECT_GT(max_height, 0.05f);
}

// Property: across a long random walk at several dt, no tick has both feet in the air (except
// Algorithm 5's documented reset of both feet), and a planted foot never moves.
TEST(Property, OneFootAlwaysPlantedAndPlantedFeetNeverSlide) {
  for (const SolverParams& params : {SolverParams::seed(), SolverParams::embody()}) {
    BodySolver solver = calibrated_solver(params);
    std::mt19937 rng(1234);
    std::uniform_real_distribution<float> unit(-1.f, 1.f);
    const float dts[] = {1.f / 30.f, 1.f / 60.f, 1.f / 90.f, 1.f / 120.f};
    SolveOutput out;
    glm::vec3 velocity{0.f}, position{0.f, 0.f, 0.f};
    float yaw = 0.f, yaw_rate = 0.f;
    std::array<FootState, 2> prev_state{FootState::planted, FootState::planted};
    std::array<glm::vec3, 2> prev_pos{};
    bool have_prev = false;
    int both_resetting_ticks = 0;
    int steps = 0;
    for (int tick = 0; tick < 6000; ++tick) {
      const float dt = dts[(tick / 500) % 4];
      velocity += glm::vec3(unit(rng), 0.f, unit(rng)) * (4.f * dt);
      velocity *= 0.98f;
      if (glm::length(velocity) > 1.5f) {
        velocity *= 1.5f / glm::length(velocity);
      }
      position += velocity * dt;
      yaw_rate = 0.97f * yaw_rate + unit(rng) * 0.3f;
      yaw += yaw_rate * dt;
      TrackingInput in =
          standing_input(position.x, position.z, yaw,
                         test::kEyeHeightM - 0.1f * (1.f + std::sin(0.3f * float(tick) * dt)));
      ASSERT_EQ(solver.step(dt, in, out), InputError::ok);
      ASSERT_TRUE(test::all_finite(out)) << "tick " << tick;
      const bool left_planted = out.feet[0].state == FootState::planted;
      const bool right_planted = out.feet[1].state == FootState::planted;
      const bool both_resetting =
          out.feet[0].state == FootState::resetting && out.feet[1].state == FootState::resetting;
      both_resetting_ticks += both_resetting;
      ASSERT_TRUE(left_planted || right_planted || both_resetting) << "tick " << tick;
      for (int f = 0; f < 2; ++f) {
        if (out.feet[f].state == FootState::planted) {
          EXPECT_EQ(out.feet[f].position_ws.y, solver.ground_y_m());
        }
        bool moved_by_event = false;
        for (int e = 0; e < out.event_count; ++e) {
          moved_by_event |= int(out.events[e].foot) == f;
          steps += out.events[e].kind == StepEventKind::step_landed;
        }
        if (have_prev && prev_state[f] == FootState::planted &&
            out.feet[f].state == FootState::planted && !moved_by_event) {
          ASSERT_EQ(out.feet[f].position_ws, prev_pos[f])
              << "foot " << f << " slid at tick " << tick;
        }
        prev_state[f] = out.feet[f].state;
        prev_pos[f] = out.feet[f].position_ws;
      }
      have_prev = true;
    }
    EXPECT_GT(steps, 20);  // the walk really walked
    EXPECT_EQ(both_resetting_ticks, 0) << "the random walk never needs Algorithm 5";
  }
}

// Counts step_started events while the HMD leans 25 cm forward over 2.5 s and holds for 1 s.
int steps_while_leaning_forward(const SolverParams& params) {
  BodySolver solver = calibrated_solver(params);
  SolveOutput out;
  int steps = 0;
  for (int tick = 0; tick < 210; ++tick) {
    const float lean = std::min(0.25f, 0.1f * kDt * float(tick));
    EXPECT_EQ(solver.step(kDt, standing_input(0.f, -lean), out), InputError::ok);
    steps += count_events(out, StepEventKind::step_started);
  }
  return steps;
}

// §3.4.1: the paper's avatar answers a lean with a step, never with its trunk.
TEST(Balance, LeaningForwardStepsBecauseTheTrunkCannotLean) {
  EXPECT_GT(steps_while_leaning_forward(SolverParams::seed()), 0);
}

// Largest angle between a foot's heading and the hips' heading after turning 90° left in place.
float foot_misalignment_after_turning(const SolverParams& params) {
  BodySolver solver = calibrated_solver(params);
  SolveOutput out;
  for (int tick = 0; tick < 180; ++tick) {
    const float yaw = std::min(1.5707963f, 1.5707963f * kDt * float(tick));
    EXPECT_EQ(solver.step(kDt, standing_input(0.f, 0.f, yaw), out), InputError::ok);
  }
  const glm::vec3 hips_forward = out.world[0].rotation * glm::vec3(0.f, 0.f, 1.f);
  float worst = 0.f;
  for (const FootOutput& foot : out.feet) {
    worst = std::max(worst, std::fabs(signed_angle_about_up(foot.heading_ws, hips_forward)));
  }
  return worst;
}

TEST(EmbodySwitches, TurnInPlaceBringsTheFeetRoundWithTheBody) {
  EXPECT_NEAR(foot_misalignment_after_turning(SolverParams::seed()), 1.5707963f, 0.05f);
  SolverParams turn = SolverParams::seed();
  turn.turn_in_place_rad = 0.7853982f;
  EXPECT_LE(foot_misalignment_after_turning(turn), 0.7853982f + 1e-3f);  // within the threshold
}

TEST(EmbodySwitches, MaxStanceWidthBringsAWideFootBackUnderTheHip) {
  SolverParams params = SolverParams::seed();
  params.max_stance_width_m = 0.35f;
  BodySolver solver = calibrated_solver(params);
  SolveOutput out;
  // Side-step right quickly, then stand: the paper's steps leave a wide stance.
  for (int tick = 0; tick < 240; ++tick) {
    const float x = std::min(0.5f, 1.0f * kDt * float(tick));
    ASSERT_EQ(solver.step(kDt, standing_input(x, 0.f), out), InputError::ok);
  }
  EXPECT_LE(glm::length(out.feet[0].position_ws - out.feet[1].position_ws), 0.35f);
}

// --- [embody] gait, posture and body model -------------------------------------------------

// Walks 4 s along -Z at 1.2 m/s with a 2 cm head bob at 1.8 steps/s; returns the step events.
std::vector<StepEvent> walk_with_head_bob(BodySolver& solver, SolveOutput& out) {
  std::vector<StepEvent> events;
  for (int tick = 0; tick < 240; ++tick) {
    const float t = kDt * float(tick);
    const float z = -(t < 0.5f ? 1.2f * t * t : 1.2f * (t - 0.25f));   // 1.2 m/s after 0.5 s
    const float bob = 0.01f * std::cos(2.f * 3.14159265f * 0.9f * t);  // minima 1.8 per s
    EXPECT_EQ(solver.step(kDt, standing_input(0.f, z, 0.f, test::kEyeHeightM - 0.01f + bob), out),
              InputError::ok);
    for (const StepEvent& event : events_of(out)) {
      if (event.kind == StepEventKind::step_started) {
        events.push_back(event);
      }
    }
  }
  return events;
}

TEST(EmbodyGait, WalkingAlternatesFeetWithFewLongStepsLandingAheadOfThePelvis) {
  const SolverParams params = SolverParams::embody();
  BodySolver solver = calibrated_solver(params);
  SolveOutput out;
  const std::vector<StepEvent> steps = walk_with_head_bob(solver, out);
  // 4.6 m walked: about 7 steps of ~0.6 m (the paper's preset takes several times more).
  ASSERT_GE(steps.size(), 5u);
  EXPECT_LE(steps.size(), 10u);
  for (std::size_t i = 1; i < steps.size(); ++i) {
    EXPECT_NE(steps[i].foot, steps[i - 1].foot) << "step " << i;
  }
  for (std::size_t i = 2; i < steps.size(); ++i) {
    EXPECT_GT(glm::length(steps[i].target_ws - steps[i].position_ws), 0.5f) << "step " << i;
  }
  // The feet end up near the body, one of them ahead of where the pelvis was at the last lift.
  EXPECT_LT(std::fabs(out.feet[0].position_ws.z - out.world[0].position.z), 0.8f);
  EXPECT_TRUE(test::all_finite(out));
}

TEST(EmbodyGait, AFootTheLegCannotReachStepsInsteadOfBeingLeftBehind) {
  // The head glides 1 m forward at walking speed (0.9 m/s, above gait_lock_min_speed_mps) with
  // the distance trigger out of the way (5 m): only the reach rule can make a foot step. Where
  // are the feet, along the walk, when the head stops?
  const auto glide = [](float unreachable_m, int& steps, float& feet_behind_m) {
    SolverParams params = SolverParams::embody();
    params.gait_trigger_m = 5.f;
    params.gait_bob_min_m = 0.f;
    params.gait_unreachable_step_m = unreachable_m;
    BodySolver solver = calibrated_solver(params);
    SolveOutput out;
    ASSERT_NO_FATAL_FAILURE(stand(solver, out));
    steps = 0;
    for (int tick = 0; tick < 67; ++tick) {
      ASSERT_EQ(solver.step(kDt, standing_input(0.f, -0.9f * kDt * float(tick)), out),
                InputError::ok);
      steps += count_events(out, StepEventKind::step_started);
    }
    // Forward is -Z: how far the feet's midpoint is behind the pelvis.
    feet_behind_m =
        0.5f * (out.feet[0].position_ws.z + out.feet[1].position_ws.z) - out.world[0].position.z;
  };
  int steps_off = 0, steps_on = 0;
  float behind_off = 0.f, behind_on = 0.f;
  ASSERT_NO_FATAL_FAILURE(glide(0.f, steps_off, behind_off));
  ASSERT_NO_FATAL_FAILURE(glide(0.05f, steps_on, behind_on));
  EXPECT_EQ(steps_off, 0);
  EXPECT_GT(behind_off, 0.8f);  // both feet still where the walk began (0.94 m)
  EXPECT_GE(steps_on, 2);
  EXPECT_LT(behind_on, 0.45f);  // 0.33 m: the feet came along
  std::printf("feet behind the pelvis after the glide: %.2f m without the rule, %.2f m with it\n",
              double(behind_off), double(behind_on));
}

int same_foot_repeats(const std::vector<StepEvent>& steps) {
  int repeats = 0;
  for (std::size_t i = 1; i < steps.size(); ++i) {
    repeats += steps[i].foot == steps[i - 1].foot;
  }
  return repeats;
}

TEST(EmbodyGait, AHeadBobMinimumStepsTheTrailingFootSoALongLeadDoesNotLimp) {
  // A long landing lead puts the foot that has just landed far ahead of its spot; picked by
  // distance, it would step again at the next minimum.
  SolverParams params = SolverParams::embody();
  params.gait_lead_s = 0.342f;
  params.gait_step_duration_s = 0.289f;
  params.gait_bob_trigger_factor = 2.954f;
  // The start the limp was found with: the feet where calibration put them. (Settled on the
  // first tick they start a little elsewhere and, the gait being chaotic, this walk happens not
  // to limp even without the rule.)
  params.settle_on_first_tick = false;
  int repeats[2];
  for (const bool trailing : {false, true}) {
    params.gait_trailing_foot_on_bob = trailing;
    BodySolver solver = calibrated_solver(params);
    SolveOutput out;
    const std::vector<StepEvent> steps = walk_with_head_bob(solver, out);
    EXPECT_GE(steps.size(), 5u);
    repeats[trailing] = same_foot_repeats(steps);
  }
  EXPECT_GE(repeats[0], 1);  // the limp the switch is there for
  EXPECT_EQ(repeats[1], 0);
}

// Walks 5 s along -Z at 1.1 m/s, the hands swinging 15 cm forward and back in counter-phase with
// a stride of 2 * step_s: the left hand is furthest forward at k * 2 step_s (left_first) or half a
// stride later. Returns the step_landed events with their time.
std::vector<std::pair<float, StepEvent>> walk_swinging_hands(BodySolver& solver, SolveOutput& out,
                                                             float step_s, bool left_first,
                                                             float* max_foot_move_m = nullptr) {
  std::vector<std::pair<float, StepEvent>> landings;
  glm::vec3 last[2] = {out.feet[0].position_ws, out.feet[1].position_ws};
  for (int tick = 0; tick < 300; ++tick) {
    const float t = kDt * float(tick);
    const float z = -(t < 0.5f ? 1.1f * t * t : 1.1f * (t - 0.25f));
    TrackingInput in = standing_input(0.f, z);
    const float swing = 0.15f * std::cos(3.14159265f * t / step_s) * (left_first ? 1.f : -1.f);
    in.left_controller.position_ws.z -= swing;  // forward is -Z
    in.right_controller.position_ws.z += swing;
    EXPECT_EQ(solver.step(kDt, in, out), InputError::ok);
    for (const StepEvent& event : events_of(out)) {
      if (event.kind == StepEventKind::step_landed) {
        landings.emplace_back(t, event);
      }
    }
    for (int f = 0; f < 2; ++f) {
      if (max_foot_move_m != nullptr && tick > 0) {
        *max_foot_move_m =
            std::max(*max_foot_move_m, glm::length(out.feet[f].position_ws - last[f]));
      }
      last[f] = out.feet[f].position_ws;
    }
  }
  return landings;
}

TEST(EmbodyGait, HandSwingNamesTheFootThatLandsAndWhen) {
  SolverParams params = SolverParams::embody();
  params.gait_hand_swing_min_m = 0.1f;
  params.gait_hand_lag_s = 0.1f;
  params.gait_lock_tolerance = 0.f;
  // A walking swing share (a swing of 0.95 of a step, almost no double support, leaves a walk that
  // starts on the wrong foot out of phase for the whole 5 s; docs/solver.md, "Hand-swing gait
  // phase").
  params.gait_swing_share = 0.8f;
  const float step_s = 0.6f;
  for (const bool left_first : {true, false}) {
    BodySolver solver = calibrated_solver(params);
    SolveOutput out;
    float max_move_m = 0.f;
    const auto landings = walk_swinging_hands(solver, out, step_s, left_first, &max_move_m);
    // Re-timed swings are re-aimed without a jump: the fastest tick of a foot is a quick landing
    // (at most 15 cm in a tick; without the re-based curve it was 23 cm).
    EXPECT_LT(max_move_m, 0.15f);
    // Once the lock has caught the phase (within two strides, even when the distance trigger had
    // started with the other foot), each landing comes about gait_hand_lag_s after a hand
    // extreme, and it is the foot opposite the forward hand: the right one after the left hand's.
    int checked = 0;
    for (const auto& [t, event] : landings) {
      if (t < 2.5f) {
        continue;
      }
      const int extreme = int(std::lround((t - 0.1f) / step_s));
      EXPECT_NEAR(t, float(extreme) * step_s + 0.1f, 0.12f) << "landing at " << t;
      const bool left_hand_forward = (extreme % 2 == 0) == left_first;
      EXPECT_EQ(event.foot, left_hand_forward ? Foot::right : Foot::left) << "landing at " << t;
      ++checked;
    }
    EXPECT_GE(checked, 4) << (left_first ? "left first" : "right first");
    EXPECT_TRUE(test::all_finite(out));
  }
}

TEST(EmbodyGait, HandsHeldStillLeaveTheGaitToTheDistanceTrigger) {
  SolverParams params = SolverParams::embody();
  params.gait_hand_swing_min_m = 0.1f;
  BodySolver with_hands = calibrated_solver(params);
  BodySolver without = calibrated_solver(SolverParams::embody());
  SolveOutput a, b;
  for (int tick = 0; tick < 300; ++tick) {
    const float t = kDt * float(tick);
    const TrackingInput in = standing_input(0.f, -(t < 0.5f ? 1.1f * t * t : 1.1f * (t - 0.25f)));
    ASSERT_EQ(with_hands.step(kDt, in, a), InputError::ok);
    ASSERT_EQ(without.step(kDt, in, b), InputError::ok);
    ASSERT_EQ(a.event_count, b.event_count) << "tick " << tick;
  }
  EXPECT_VEC3_NEAR(a.feet[0].position_ws, b.feet[0].position_ws, 1e-6f);
  EXPECT_VEC3_NEAR(a.feet[1].position_ws, b.feet[1].position_ws, 1e-6f);
}

TEST(EmbodyBodyModel, LegSlackBendsTheStandingKneesForward) {
  SolverParams params = SolverParams::embody();
  params.leg_slack_ratio = 0.04f;
  BodySolver solver = calibrated_solver(params);
  SolveOutput out;
  ASSERT_NO_FATAL_FAILURE(stand(solver, out));
  const glm::vec3 forward{0.f, 0.f, -1.f};  // the user faces -Z
  for (const auto& [hip, knee, ankle] :
       {std::tuple{Joint::left_upper_leg, Joint::left_lower_leg, Joint::left_foot},
        std::tuple{Joint::right_upper_leg, Joint::right_lower_leg, Joint::right_foot}}) {
    const glm::vec3 h = out.world[index_of(hip)].position;
    const glm::vec3 k = out.world[index_of(knee)].position;
    const glm::vec3 a = out.world[index_of(ankle)].position;
    // The knee sticks out in front of the hip-ankle line, and the leg still reaches the foot.
    EXPECT_GT(glm::dot(k - 0.5f * (h + a), forward), 0.04f);
    EXPECT_LT(a.y, 0.08f);
  }
  EXPECT_EQ(out.ik_unreachable_mask & (kIkLeftLeg | kIkRightLeg), 0);
}

TEST(EmbodyGait, StandingStillAndLookingRoundTakesNoStep) {
  BodySolver solver = calibrated_solver(SolverParams::embody());
  SolveOutput out;
  int steps = 0;
  for (int tick = 0; tick < 240; ++tick) {
    // Look 60 degrees left for 0.3 s every second: a glance, not a turn.
    const float yaw = (tick % 60) < 18 ? 1.0471976f : 0.f;
    ASSERT_EQ(solver.step(kDt, standing_input(0.f, 0.f, yaw), out), InputError::ok);
    steps += count_events(out, StepEventKind::step_started);
  }
  EXPECT_EQ(steps, 0);
}

TEST(EmbodyGait, TurningInPlaceBringsTheFeetRound) {
  const SolverParams params = SolverParams::embody();
  BodySolver solver = calibrated_solver(params);
  SolveOutput out;
  for (int tick = 0; tick < 240; ++tick) {
    const float yaw = std::min(1.5707963f, 1.5707963f * kDt * float(tick));
    ASSERT_EQ(solver.step(kDt, standing_input(0.f, 0.f, yaw), out), InputError::ok);
  }
  const glm::vec3 heading{-1.f, 0.f, 0.f};  // facing -Z turned 90 degrees left
  for (const FootOutput& foot : out.feet) {
    // The toes point along the user's heading (the body faces it).
    EXPECT_NEAR(glm::length(foot.heading_ws), 1.f, 1e-5f);
    EXPECT_LE(std::fabs(signed_angle_about_up(foot.heading_ws, heading)),
              params.turn_in_place_rad + 1e-3f);
  }
}

TEST(EmbodyPosture, CrouchLowersThePelvisAndBendsItBehindTheHead) {
  BodySolver solver = calibrated_solver(SolverParams::embody());
  SolveOutput out;
  for (int tick = 0; tick < 60; ++tick) {
    ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
  }
  const glm::vec3 standing_pelvis = out.world[0].position;
  for (int tick = 0; tick < 60; ++tick) {
    ASSERT_EQ(solver.step(kDt, standing_input(0.f, 0.f, 0.f, test::kEyeHeightM - 0.4f), out),
              InputError::ok);
  }
  const glm::vec3 pelvis = out.world[0].position;
  const glm::vec3 head = out.world[index_of(Joint::head)].position;
  // The pelvis takes part of the 0.4 m drop (past the dead zone, crouch_pelvis_share of the rest,
  // less where the deep bend's saturation and the trunk's lean share it out), far less than the
  // head ...
  EXPECT_GT(standing_pelvis.y - pelvis.y, 0.15f);
  EXPECT_LT(standing_pelvis.y - pelvis.y, 0.3f);
  // ... and the trunk flexes for the rest: the pelvis sits behind (+Z) the head.
  EXPECT_GT(pelvis.z - head.z, 0.25f);
  EXPECT_EQ(out.event_count, 0);
}

TEST(EmbodyPosture, ReachingToTheFloorBendsOverRatherThanSittingOnIt) {
  // The eyes go down from 1.63 m to 0.6 m (picking something up from the floor). With every lean
  // held to 0.7 of the trunk and the pelvis taking its full share of the drop, the pelvis ends a
  // hand's breadth above the floor; with the knees' limit and a crouch that may bend the trunk
  // nearly flat, it stays near half its standing height, well behind the head.
  const auto pelvis_at_the_bottom = [](float max_drop_share, float max_lean_share) {
    SolverParams params = SolverParams::embody();
    params.crouch_pelvis_max_drop_share = max_drop_share;
    params.crouch_max_lean_share = max_lean_share;
    BodySolver solver = calibrated_solver(params);
    SolveOutput out;
    for (int tick = 0; tick < 120; ++tick) {
      const float eye =
          test::kEyeHeightM - (test::kEyeHeightM - 0.6f) * std::min(1.f, float(tick) / 60.f);
      TrackingInput in = standing_input(0.f, 0.f, 0.f, eye);
      in.hmd.orientation_ws = glm::angleAxis(-1.2f, glm::vec3(1.f, 0.f, 0.f));  // looking down
      EXPECT_EQ(solver.step(kDt, in, out), InputError::ok);
    }
    EXPECT_TRUE(test::all_finite(out));
    return out.world[index_of(Joint::hips)].position;
  };
  const glm::vec3 sitting = pelvis_at_the_bottom(0.f, 0.f);
  const glm::vec3 bent = pelvis_at_the_bottom(0.5f, 0.95f);
  std::printf(
      "pelvis with the eyes at 0.6 m: %.2f m up without the limits, %.2f m with them "
      "(%.2f m behind the eyes)\n",
      sitting.y, bent.y, bent.z);
  EXPECT_LT(sitting.y, 0.3f);
  EXPECT_GT(bent.y, 0.4f);
  EXPECT_GT(bent.z, 0.4f);  // forward is -Z: the pelvis is behind the head
}

TEST(EmbodyPosture, HandsHangingBehindTheEyesMoveThePelvisBack) {
  SolverParams params = SolverParams::embody();
  BodySolver solver = calibrated_solver(params);
  SolveOutput out;
  TrackingInput in = standing_input();
  for (int tick = 0; tick < 60; ++tick) {
    ASSERT_EQ(solver.step(kDt, in, out), InputError::ok);
  }
  const float upright = out.world[0].position.z - out.world[index_of(Joint::head)].position.z;
  // Bent over a ball: the hands hang 0.1 m further behind the eyes (gain x 0.1 m stays below the
  // lean's limit of 0.7 trunk lengths).
  in.left_controller.position_ws.z += 0.1f;
  in.right_controller.position_ws.z += 0.1f;
  for (int tick = 0; tick < 120; ++tick) {
    ASSERT_EQ(solver.step(kDt, in, out), InputError::ok);
  }
  const float bent = out.world[0].position.z - out.world[index_of(Joint::head)].position.z;
  EXPECT_NEAR(bent - upright, params.hunch_from_hands_gain * 0.1f, 0.03f);
}

TEST(EmbodyBodyModel, JointCentreProportionsPutHeadNeckAndShouldersWhereCapturesHaveThem) {
  BodySolver solver = calibrated_solver(SolverParams::embody());
  SolveOutput out;
  ASSERT_NO_FATAL_FAILURE(stand(solver, out));
  const float h = solver.stature_m();
  EXPECT_NEAR(out.world[index_of(Joint::head)].position.y, 0.910f * h, 0.01f);
  EXPECT_NEAR(out.world[index_of(Joint::neck)].position.y, 0.865f * h, 0.01f);
  EXPECT_NEAR(glm::length(out.world[index_of(Joint::left_upper_arm)].position -
                          out.world[index_of(Joint::right_upper_arm)].position),
              0.215f * h, 0.005f);
  EXPECT_NEAR(glm::length(out.feet[0].position_ws - out.feet[1].position_ws),
              SolverParams::embody().stance_width_m, 0.01f);
}

TEST(TrackingLoss, ResetsBothFeetForHalfASecondThenPlantsThemAtNeutral) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  ASSERT_NO_FATAL_FAILURE(stand(solver, out));
  TrackingInput lost = standing_input();
  lost.valid_mask = kHmdValid | kRightValid;  // the left controller disappears
  ASSERT_EQ(solver.step(kDt, lost, out), InputError::ok);
  ASSERT_EQ(out.event_count, 2);
  EXPECT_EQ(out.events[0].kind, StepEventKind::reset_started);
  EXPECT_EQ(out.events[1].kind, StepEventKind::reset_started);
  int ticks = 0;
  for (;;) {
    ASSERT_EQ(solver.step(kDt, lost, out), InputError::ok);
    ++ticks;
    if (out.event_count > 0) {
      break;
    }
    ASSERT_EQ(out.feet[0].state, FootState::resetting);
    ASSERT_EQ(out.feet[1].state, FootState::resetting);
    ASSERT_LT(ticks, 100);
  }
  EXPECT_EQ(ticks, 30);  // 0.5 s at 60 Hz
  EXPECT_EQ(out.events[0].kind, StepEventKind::reset_ended);
  EXPECT_EQ(out.feet[0].state, FootState::planted);
  EXPECT_EQ(out.feet[1].state, FootState::planted);
  // Neutral: under the hip joints, on the ground, facing the body's heading.
  const glm::vec3 left_hip = out.world[index_of(Joint::left_upper_leg)].position;
  EXPECT_NEAR(out.feet[0].position_ws.x, left_hip.x, 0.02f);
  EXPECT_EQ(out.feet[0].position_ws.y, solver.ground_y_m());
}

TEST(TrackingLoss, HeldHmdKeepsTheBodyStill) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
  const glm::vec3 head = out.world[index_of(Joint::head)].position;
  TrackingInput lost = standing_input(3.f, 3.f);  // garbage in an untracked pose is ignored
  lost.valid_mask = 0;
  for (int tick = 0; tick < 60; ++tick) {
    ASSERT_EQ(solver.step(kDt, lost, out), InputError::ok);
  }
  EXPECT_VEC3_NEAR(out.world[index_of(Joint::head)].position, head, 1e-6f);
}

TEST(Ik, ArmsReachTrackedControllersAndReportUnreachableOnes) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  TrackingInput in = standing_input();
  ASSERT_EQ(solver.step(kDt, in, out), InputError::ok);
  EXPECT_EQ(out.ik_unreachable_mask & (kIkLeftArm | kIkRightArm), 0);
  const glm::vec3 wrist = in.left_controller.position_ws +
                          in.left_controller.orientation_ws * glm::vec3(0.f, 0.f, 0.07f);
  EXPECT_VEC3_NEAR(out.world[index_of(Joint::left_hand)].position, wrist, 1e-4f);
  in.right_controller.position_ws += glm::vec3(2.f, 0.f, 0.f);
  ASSERT_EQ(solver.step(kDt, in, out), InputError::ok);
  EXPECT_EQ(out.ik_unreachable_mask & kIkRightArm, kIkRightArm);
  EXPECT_EQ(out.ik_unreachable_mask & kIkLeftArm, 0);
}

TEST(Ik, TheElbowBendsWhereTheControllersOrientationPutsTheForearm) {
  // The left hand reaches forward at chest height, the controller held so that its +Z (back
  // along the forearm) points back and up: the elbow is raised, a chicken wing. The fixed pole
  // (down, back, out) puts the elbow below the shoulder-wrist line; the controller's orientation
  // puts it above.
  const auto elbow_height_over_line = [](float from_controller) {
    SolverParams params = SolverParams::embody();
    params.elbow_from_controller = from_controller;
    BodySolver solver = calibrated_solver(params);
    SolveOutput out;
    TrackingInput in = standing_input();
    in.left_controller.position_ws = in.hmd.position_ws + glm::vec3(-0.15f, -0.35f, -0.35f);
    // +Z towards the back and up: 60° up from the backwards horizontal, about the avatar's left.
    in.left_controller.orientation_ws = glm::angleAxis(-1.0472f, glm::vec3(1.f, 0.f, 0.f));
    for (int tick = 0; tick < 30; ++tick) {
      EXPECT_EQ(solver.step(kDt, in, out), InputError::ok);
    }
    const glm::vec3 shoulder = out.world[index_of(Joint::left_upper_arm)].position;
    const glm::vec3 elbow = out.world[index_of(Joint::left_lower_arm)].position;
    const glm::vec3 wrist = out.world[index_of(Joint::left_hand)].position;
    const float t =
        glm::dot(elbow - shoulder, wrist - shoulder) / glm::dot(wrist - shoulder, wrist - shoulder);
    return (elbow - (shoulder + t * (wrist - shoulder))).y;
  };
  const float fixed = elbow_height_over_line(0.f);
  const float guided = elbow_height_over_line(0.8f);
  std::printf(
      "elbow above the shoulder-wrist line: %.3f m with the fixed pole, %.3f m guided by "
      "the controller\n",
      fixed, guided);
  EXPECT_LT(fixed, -0.02f);
  EXPECT_GT(guided, 0.02f);
}

TEST(Ik, LegsReachPlantedFeetWhenStanding) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
  EXPECT_EQ(out.ik_unreachable_mask & (kIkLeftLeg | kIkRightLeg), 0);
  const glm::vec3 ankle = out.world[index_of(Joint::left_foot)].position;
  EXPECT_NEAR(ankle.x, out.feet[0].position_ws.x, 1e-4f);
  EXPECT_NEAR(ankle.z, out.feet[0].position_ws.z, 1e-4f);
}

TEST(Pose, LocalTransformsRebuildTheWorldTransforms) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  ASSERT_EQ(solver.step(kDt, standing_input(0.1f, -0.1f, 0.5f), out), InputError::ok);
  for (int i = 1; i < kJointCount; ++i) {
    const JointTransform& parent = out.world[kHumanoidParents[i]];
    EXPECT_QUAT_NEAR(parent.rotation * out.local[i].rotation, out.world[i].rotation, 1e-3f);
    EXPECT_VEC3_NEAR(parent.position + parent.rotation * out.local[i].position,
                     out.world[i].position, 1e-5f);
  }
}

// Forward kinematics agree with the solved positions: each bone's world rotation turns its child's
// rest offset into the direction of the child (the spine is excluded: the hips stay upright while
// the trunk tilts). Checked on a bent, leaning, turned pose.
TEST(Pose, BoneRotationsPointAtTheirChildren) {
  BodySolver solver = calibrated_solver(SolverParams::embody());
  SolveOutput out;
  TrackingInput in = standing_input(0.1f, -0.1f, 0.7f, test::kEyeHeightM - 0.3f);
  in.left_controller.position_ws += glm::vec3(0.1f, 0.3f, -0.2f);
  in.right_controller.position_ws += glm::vec3(-0.1f, 0.1f, -0.3f);
  for (int tick = 0; tick < 30; ++tick) {
    ASSERT_EQ(solver.step(kDt, in, out), InputError::ok);
  }
  const auto rest = solver.rest_offsets_ls();
  for (int i = 1; i < kJointCount; ++i) {
    if (i == index_of(Joint::spine)) {
      continue;
    }
    const JointTransform& parent = out.world[kHumanoidParents[i]];
    const glm::vec3 actual = glm::normalize(out.world[i].position - parent.position);
    const glm::vec3 expected = glm::normalize(parent.rotation * rest[i]);
    SCOPED_TRACE(joint_name(static_cast<Joint>(i)));
    EXPECT_VEC3_NEAR(actual, expected, 2e-3f);
  }
}

TEST(Pose, UserFacingMinusZGivesHipsAHalfTurnAboutY) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
  EXPECT_QUAT_NEAR(out.world[0].rotation, glm::quat(0.f, 0.f, 1.f, 0.f), 1e-4f);
  // The avatar's left (+X in model space) is the user's left (-X in world space).
  EXPECT_LT(out.world[index_of(Joint::left_upper_leg)].position.x, 0.f);
}

TEST(Degenerate, HmdExactlyAboveCopGivesZeroThetaAndNoStep) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
  // Move the HMD so the COM sits exactly over COP: run until settled, then check θ ~ 0, φ finite.
  for (int tick = 0; tick < 60; ++tick) {
    ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
  }
  EXPECT_LT(out.theta_rad, 0.02f);
  EXPECT_TRUE(std::isfinite(out.phi_rad));
  EXPECT_FALSE(out.imbalanced);
  EXPECT_EQ(out.event_count, 0);
}

TEST(Degenerate, LookingStraightDownOrUpKeepsAFiniteHeading) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  for (const float pitch : {-1.5707963f, 1.5707963f}) {
    TrackingInput in = standing_input();
    in.hmd.orientation_ws = glm::angleAxis(pitch, glm::vec3(1.f, 0.f, 0.f));
    ASSERT_EQ(solver.step(kDt, in, out), InputError::ok);
    EXPECT_TRUE(test::all_finite(out));
    // Heading still -Z: hips keep the half turn.
    EXPECT_QUAT_NEAR(out.world[0].rotation, glm::quat(0.f, 0.f, 1.f, 0.f), 1e-3f);
  }
}

TEST(Degenerate, ControllersOnTheShouldersAndOnTheHeadStayFinite) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
  TrackingInput in = standing_input();
  in.left_controller.position_ws = out.world[index_of(Joint::left_upper_arm)].position;
  in.right_controller.position_ws = in.hmd.position_ws;
  for (int tick = 0; tick < 10; ++tick) {
    ASSERT_EQ(solver.step(kDt, in, out), InputError::ok);
    EXPECT_TRUE(test::all_finite(out));
  }
}

TEST(Degenerate, CrouchingBelowLegReachReportsUnreachableLegs) {
  BodySolver solver = calibrated_solver();
  SolveOutput out;
  for (int tick = 0; tick < 30; ++tick) {
    ASSERT_EQ(solver.step(kDt, standing_input(0.f, 0.f, 0.f, 2.0f), out), InputError::ok);
  }
  EXPECT_NE(out.ik_unreachable_mask & (kIkLeftLeg | kIkRightLeg), 0);  // on tiptoe beyond reach
  EXPECT_TRUE(test::all_finite(out));
}

TEST(Errors, StepRejectsBadInputAndLeavesOutputUntouched) {
  BodySolver solver;
  SolveOutput out;
  EXPECT_EQ(solver.step(kDt, standing_input(), out), InputError::not_calibrated);
  solver = calibrated_solver();
  ASSERT_EQ(solver.step(kDt, standing_input(), out), InputError::ok);
  const SolveOutput before = out;
  TrackingInput bad = standing_input();
  bad.hmd.orientation_ws = glm::quat(0.5f, 0.f, 0.f, 0.f);
  EXPECT_EQ(solver.step(kDt, bad, out), InputError::non_unit_rotation);
  EXPECT_EQ(solver.step(0.f, standing_input(), out), InputError::bad_dt);
  EXPECT_EQ(solver.step(std::nanf(""), standing_input(), out), InputError::bad_dt);
  EXPECT_EQ(std::memcmp(&before.world, &out.world, sizeof(out.world)), 0);
  EXPECT_EQ(before.com_ws, out.com_ws);
}

TEST(Errors, CalibrationRejectsBadProfileAndUntrackedHmd) {
  BodySolver solver;
  EXPECT_EQ(
      solver.calibrate(BodyProfile{Sex::male, 1.f, 1.7f}, SolverParams::seed(), standing_input()),
      CalibrationError::bad_profile);
  TrackingInput in = standing_input();
  in.valid_mask = kLeftValid | kRightValid;
  EXPECT_EQ(solver.calibrate(BodyProfile{}, SolverParams::seed(), in),
            CalibrationError::hmd_not_tracked);
  EXPECT_EQ(solver.calibrate(BodyProfile{}, SolverParams::embody(), standing_input(0, 0, 0, 0.5f)),
            CalibrationError::height_out_of_range);
  EXPECT_FALSE(solver.calibrated());
}

TEST(Calibration, EmbodyScalesTheAvatarToTheEyeHeight) {
  BodySolver solver;
  ASSERT_EQ(solver.calibrate(BodyProfile{}, SolverParams::embody(), standing_input(0, 0, 0, 1.5f)),
            CalibrationError::ok);
  EXPECT_NEAR(solver.stature_m(), 1.5f / 0.936f, 1e-5f);
  EXPECT_EQ(solver.ground_y_m(), 0.f);
}

TEST(Calibration, TakesTheAvatarsOwnProportions) {
  // The default proportions through the overload give the same body, bit for bit.
  BodySolver plain = calibrated_solver(SolverParams::embody());
  BodySolver same;
  ASSERT_EQ(same.calibrate(BodyProfile::average_male(), SolverParams::embody(), standing_input(),
                           joint_centre_proportions(Sex::male)),
            CalibrationError::ok);
  SolveOutput a, b;
  ASSERT_EQ(plain.step(kDt, standing_input(), a), InputError::ok);
  ASSERT_EQ(same.step(kDt, standing_input(), b), InputError::ok);
  EXPECT_EQ(std::memcmp(&a.world, &b.world, sizeof(a.world)), 0);

  // Longer legs (hip joints at 0.58 H instead of 0.55 H, knees at 0.30 H): the rest pose has
  // them and the standing avatar's hip joints are higher by the difference.
  HumanoidProportions leggy = joint_centre_proportions(Sex::male);
  leggy.hip_height = 0.58f;
  leggy.knee_height = 0.30f;
  BodySolver solver;
  ASSERT_EQ(
      solver.calibrate(BodyProfile::average_male(), SolverParams::seed(), standing_input(), leggy),
      CalibrationError::ok);
  const float h = solver.stature_m();
  const auto& rest = solver.rest_offsets_ls();
  EXPECT_NEAR(glm::length(rest[index_of(Joint::left_lower_leg)]), (0.58f - 0.30f) * h, 1e-5f);
  EXPECT_NEAR(glm::length(rest[index_of(Joint::left_foot)]), (0.30f - 0.030f) * h, 1e-5f);
  EXPECT_NEAR(rest[index_of(Joint::hips)].y, 0.58f * h, 1e-5f);
}

TEST(Errors, CalibrationRejectsProportionsThatAreNotABody) {
  BodySolver solver;
  HumanoidProportions p = default_proportions(Sex::male);
  p.knee_height = p.hip_height + 0.01f;  // knees above the hips
  EXPECT_EQ(solver.calibrate(BodyProfile{}, SolverParams::seed(), standing_input(), p),
            CalibrationError::bad_proportions);
  p = default_proportions(Sex::male);
  p.upper_arm_length = std::nanf("");
  EXPECT_EQ(solver.calibrate(BodyProfile{}, SolverParams::seed(), standing_input(), p),
            CalibrationError::bad_proportions);
  p = default_proportions(Sex::male);
  p.chin_height = 0.95f;  // the head joint above the eyes (SolverParams::eye_height_ratio 0.936)
  EXPECT_EQ(solver.calibrate(BodyProfile{}, SolverParams::seed(), standing_input(), p),
            CalibrationError::bad_proportions);
  EXPECT_FALSE(solver.calibrated());
  EXPECT_EQ(to_string(CalibrationError::bad_proportions), "bad_proportions");
}

// §3.2: the paper's avatar keeps its size and the ground moves.
TEST(Calibration, TheSeedKeepsTheAvatarsSizeAndMovesTheGroundToMatchEyeHeight) {
  const SolverParams params = SolverParams::seed();
  ASSERT_EQ(params.calibration_mode, CalibrationMode::fixed_avatar_ground_offset);
  BodySolver solver;
  ASSERT_EQ(solver.calibrate(BodyProfile{Sex::female, 60.f, 1.70f}, params,
                             standing_input(0, 0, 0, 1.5f)),
            CalibrationError::ok);
  EXPECT_FLOAT_EQ(solver.stature_m(), 1.70f);
  EXPECT_NEAR(solver.ground_y_m(), 1.5f - 0.936f * 1.70f, 1e-5f);
  SolveOutput out;
  ASSERT_EQ(solver.step(kDt, standing_input(0, 0, 0, 1.5f), out), InputError::ok);
  EXPECT_EQ(out.feet[0].position_ws.y, solver.ground_y_m());
}

TEST(Calibration, SettleOnFirstTickStandsTheFeetUnderAHunchedUsersPelvis) {
  // Calibrated bent over a table: the hands hang 35 cm behind the eyes, so the hunch puts the
  // pelvis well behind the head. The paper's calibration stands the feet under the head.
  TrackingInput hunched = standing_input();
  hunched.left_controller.position_ws.z += 0.3f;
  hunched.right_controller.position_ws.z += 0.3f;
  const auto first_tick = [&](bool settle) {
    SolverParams params = SolverParams::embody();
    params.settle_on_first_tick = settle;
    BodySolver solver;
    EXPECT_EQ(solver.calibrate(BodyProfile::average_male(), params, hunched), CalibrationError::ok);
    SolveOutput out;
    EXPECT_EQ(solver.step(kDt, hunched, out), InputError::ok);
    const glm::vec3 feet = 0.5f * (out.feet[0].position_ws + out.feet[1].position_ws);
    const glm::vec3 pelvis = out.world[index_of(Joint::hips)].position;
    SolveOutput later;
    for (int tick = 0; tick < 120; ++tick) {
      EXPECT_EQ(solver.step(kDt, hunched, later), InputError::ok);
    }
    const glm::vec3 settled = later.world[index_of(Joint::hips)].position;
    return std::pair{glm::length(glm::vec2(feet.x - pelvis.x, feet.z - pelvis.z)),
                     glm::length(settled - pelvis)};
  };
  const auto [off_feet_m, off_drift_m] = first_tick(false);
  const auto [on_feet_m, on_drift_m] = first_tick(true);
  std::printf(
      "feet midpoint to pelvis on the first tick: %.3f m (paper), %.3f m (settled); "
      "pelvis moves %.3f / %.3f m over the next 2 s\n",
      off_feet_m, on_feet_m, off_drift_m, on_drift_m);
  EXPECT_GT(off_feet_m, 0.02f);  // under the head, not the pelvis
  EXPECT_GT(off_drift_m, 0.2f);  // then the pelvis slides back as the hunch filter fills
  EXPECT_LT(on_feet_m, 1e-3f);
  EXPECT_LT(on_drift_m, 0.01f);  // settled: it starts where it stays
}

TEST(Trunk, TheShouldersKeepTheHeadsHeadingWhileThePelvisTwistsTowardsTheFeet) {
  // Standing, the user turns the head 0.6 rad (34°) left in 0.3 s and holds it: the feet turn in
  // place behind. The pelvis twists part-way (hips_yaw_feet_weight); the shoulders face where the
  // HMD faces throughout, so a foot's step never swings them (nor the elbows' pole).
  // Angle on the ground between a body's left-minus-right line and the user's left, which for
  // an HMD turned `yaw` from facing -Z is (-cos yaw, 0, sin yaw).
  const auto off_left = [](const glm::vec3& left_minus_right, float yaw) {
    const glm::vec3 line = glm::normalize(glm::vec3(left_minus_right.x, 0.f, left_minus_right.z));
    const float cos = glm::dot(line, glm::vec3(-std::cos(yaw), 0.f, std::sin(yaw)));
    return std::acos(std::clamp(cos, -1.f, 1.f));
  };
  BodySolver solver = calibrated_solver(SolverParams::embody());
  SolveOutput out;
  ASSERT_NO_FATAL_FAILURE(stand(solver, out));
  float worst_shoulders = 0.f, most_pelvis = 0.f;
  for (int tick = 0; tick < 90; ++tick) {
    const float yaw = 0.6f * std::min(1.f, float(tick) / 18.f);
    ASSERT_EQ(solver.step(kDt, standing_input(0.f, 0.f, yaw), out), InputError::ok);
    const auto& w = out.world;
    worst_shoulders =
        std::max(worst_shoulders, off_left(w[index_of(Joint::left_upper_arm)].position -
                                               w[index_of(Joint::right_upper_arm)].position,
                                           yaw));
    most_pelvis = std::max(most_pelvis, off_left(w[index_of(Joint::left_upper_leg)].position -
                                                     w[index_of(Joint::right_upper_leg)].position,
                                                 yaw));
  }
  std::printf("turning 0.6 rad: shoulders at most %.3f rad off the HMD's heading, pelvis %.3f\n",
              worst_shoulders, most_pelvis);
  EXPECT_LT(worst_shoulders, 0.02f);
  EXPECT_GT(most_pelvis, 0.1f);  // the twist is there: the pelvis lags towards the feet
}

TEST(Trunk, SpringDamperSettlesWithoutOvershootAtEveryDt) {
  glm::vec3 settled[2];
  int k = 0;
  for (const float dt : {1.f / 30.f, 1.f / 120.f}) {
    BodySolver solver = calibrated_solver();
    SolveOutput out;
    ASSERT_EQ(solver.step(dt, standing_input(), out), InputError::ok);
    const float start_y = out.world[0].position.y;
    float min_y = start_y;
    const TrackingInput crouch = standing_input(0.f, 0.f, 0.f, test::kEyeHeightM - 0.2f);
    for (int tick = 0; tick < int(2.f / dt); ++tick) {
      ASSERT_EQ(solver.step(dt, crouch, out), InputError::ok);
      min_y = std::min(min_y, out.world[0].position.y);
    }
    const float final_y = out.world[0].position.y;
    EXPECT_NEAR(start_y - final_y, 0.2f, 0.01f);
    EXPECT_GE(min_y, final_y - 1e-3f);  // critically damped: no overshoot
    settled[k++] = out.world[0].position;
  }
  EXPECT_VEC3_NEAR(settled[0], settled[1], 1e-3f);
}

// Walking at a constant 1.2 m/s along -Z: how far the pelvis trails the neck, minus that distance
// standing (the seed's trunk hangs straight below the neck, so only the spring's lag is left).
float pelvis_lag_walking_m(float feedforward) {
  SolverParams params = SolverParams::seed();
  params.trunk_velocity_feedforward = feedforward;
  BodySolver solver = calibrated_solver(params);
  SolveOutput out;
  float lag = 0.f;
  for (int tick = 0; tick < 180; ++tick) {
    const float t = kDt * float(tick);
    EXPECT_EQ(solver.step(kDt, standing_input(0.f, t < 1.f ? 0.f : -1.2f * (t - 1.f)), out),
              InputError::ok);
    const float neck_ahead = out.world[0].position.z - out.world[index_of(Joint::neck)].position.z;
    if (tick == 59) {
      lag = -neck_ahead;  // standing: the reference
    }
    if (tick == 179) {
      lag += neck_ahead;
    }
  }
  return lag;
}

TEST(Trunk, VelocityFeedForwardRemovesThePelvisLagBehindAWalkingHead) {
  // The critically damped spring (ω = 40 rad/s) trails a ramp by 2 v / ω = 6 cm.
  EXPECT_NEAR(pelvis_lag_walking_m(0.f), 0.06f, 0.01f);
  EXPECT_NEAR(pelvis_lag_walking_m(1.f), 0.f, 0.005f);
  EXPECT_NEAR(pelvis_lag_walking_m(0.5f), 0.03f, 0.007f);
}

TEST(Trunk, TheFeedForwardKeepsUpWithAWalkNotWithEveryBounce) {
  // Walking at 1.2 m/s with the head bouncing 2 cm at 4 Hz (a hop's rhythm): with the whole
  // feed-forward the pelvis bounces with the head; with none on the vertical the spring smooths
  // the bounce, and the walk is still followed without lag.
  const auto run = [](float vertical_share, float& bounce_m, float& lag_m) {
    SolverParams params = SolverParams::seed();
    params.trunk_velocity_feedforward = 1.f;
    params.trunk_feedforward_vertical_share = vertical_share;
    BodySolver solver = calibrated_solver(params);
    SolveOutput out;
    float low = 1e9f, high = -1e9f, reference = 0.f;
    for (int tick = 0; tick < 240; ++tick) {
      const float t = kDt * float(tick);
      const float z = t < 1.f ? 0.f : -1.2f * (t - 1.f);
      const float bob = t < 1.f ? 0.f : 0.02f * std::sin(2.f * 3.14159265f * 4.f * t);
      EXPECT_EQ(solver.step(kDt, standing_input(0.f, z, 0.f, test::kEyeHeightM + bob), out),
                InputError::ok);
      const float neck_ahead =
          out.world[0].position.z - out.world[index_of(Joint::neck)].position.z;
      if (tick == 59) {
        reference = neck_ahead;
      }
      if (tick >= 180) {
        low = std::min(low, out.world[0].position.y);
        high = std::max(high, out.world[0].position.y);
      }
      lag_m = neck_ahead - reference;
    }
    bounce_m = high - low;
  };
  float bounce_all = 0.f, lag_all = 0.f, bounce_none = 0.f, lag_none = 0.f;
  run(1.f, bounce_all, lag_all);
  run(0.f, bounce_none, lag_none);
  std::printf(
      "pelvis bounce %.3f m with the vertical feed-forward, %.3f m without; walking lag "
      "%.3f / %.3f m\n",
      bounce_all, bounce_none, lag_all, lag_none);
  EXPECT_GT(bounce_all, 0.035f);              // the head's 4 cm, passed through
  EXPECT_LT(bounce_none, 0.7f * bounce_all);  // smoothed
  EXPECT_LT(std::fabs(lag_none), 0.005f);     // and the walk still followed
}

TEST(Trunk, ATeleportedHeadDoesNotFlingThePelvisPastIt) {
  // VR locomotion teleports: the HMD jumps 3 m in one tick. The feed-forward sees a 180 m/s
  // target for that tick; the pelvis must still end up under the head, not beyond it.
  BodySolver solver = calibrated_solver(SolverParams::embody());
  SolveOutput out;
  ASSERT_NO_FATAL_FAILURE(stand(solver, out));
  float farthest_past_m = 0.f;
  for (int tick = 0; tick < 120; ++tick) {
    ASSERT_EQ(solver.step(kDt, standing_input(0.f, -3.f), out), InputError::ok);
    const float z = out.world[0].position.z;
    farthest_past_m = std::max(farthest_past_m, -3.f - z);  // beyond the head along -Z
  }
  EXPECT_LT(farthest_past_m, 0.05f);  // measured 1.4 cm
  std::printf("teleport: the pelvis went %.1f cm past the head\n", 100.0 * farthest_past_m);
  EXPECT_NEAR(out.world[0].position.z, out.world[index_of(Joint::neck)].position.z, 0.12f);
  EXPECT_TRUE(test::all_finite(out));
}

// --- Determinism ---------------------------------------------------------------------------

std::uint64_t hash_output(std::uint64_t h, const SolveOutput& out) {
  const auto v3 = [&](const glm::vec3& v) { h = fnv1a(fnv1a(fnv1a(h, v.x), v.y), v.z); };
  const auto q4 = [&](const glm::quat& q) {
    h = fnv1a(fnv1a(fnv1a(fnv1a(h, q.x), q.y), q.z), q.w);
  };
  for (int i = 0; i < kJointCount; ++i) {
    v3(out.world[i].position);
    q4(out.world[i].rotation);
    v3(out.local[i].position);
    q4(out.local[i].rotation);
  }
  v3(out.com_ws);
  v3(out.cop_ws);
  v3(out.q_ws);
  h = fnv1a(fnv1a(h, out.theta_rad), out.phi_rad);
  for (const FootOutput& f : out.feet) {
    h = fnv1a(h, float(f.state));
    h = fnv1a(h, f.progress);
    v3(f.position_ws);
  }
  h = fnv1a(h, float(out.event_count));
  return h;
}

std::uint64_t run_scripted(const SolverParams& params,
                           const BodyProfile& profile = BodyProfile::average_male()) {
  BodySolver solver;
  EXPECT_EQ(solver.calibrate(profile, params, standing_input()), CalibrationError::ok);
  SolveOutput out;
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (int tick = 0; tick < 10000; ++tick) {
    EXPECT_EQ(solver.step(1.f / 60.f, test::scripted_session(tick), out), InputError::ok);
    h = hash_output(h, out);
  }
  return h;
}

// The committed hashes of 10,000 scripted ticks, one per preset the server can run (embody, and
// embody with a fixed avatar when calibration falls back to it) and the paper's seed; the match
// preset's is in match_gait_test.cpp.
// They change whenever the solver's arithmetic changes; update them deliberately, and say why in
// the commit. A hash computed twice in one process could not catch a change; these can.
TEST(Determinism, SeedMatchesItsCommittedHash) {
  constexpr std::uint64_t kExpected = 0x190e4551fcacdbd7ull;
  const std::uint64_t got = run_scripted(SolverParams::seed());
  EXPECT_EQ(got, kExpected) << std::hex << "got 0x" << got;
}

TEST(Determinism, EmbodyMatchesItsCommittedHash) {
  constexpr std::uint64_t kExpected = 0xf8117b2d55e44d32ull;
  const std::uint64_t got = run_scripted(SolverParams::embody());
  EXPECT_EQ(got, kExpected) << std::hex << "got 0x" << got;
}

// The server's fallback when the eye height implies no possible stature: embody() with the
// avatar kept at the profile's height and the ground moved (hub_tick.cpp). A 1.90 m profile, so
// the ground really moves (by 1.63 - 0.936 x 1.90 = -0.15 m).
TEST(Determinism, EmbodyWithAFixedAvatarMatchesItsCommittedHash) {
  SolverParams params = SolverParams::embody();
  params.calibration_mode = CalibrationMode::fixed_avatar_ground_offset;
  BodyProfile tall = BodyProfile::average_male();
  tall.height_m = 1.9f;
  constexpr std::uint64_t kExpected = 0x40eaf11c2a17f6c6ull;
  const std::uint64_t got = run_scripted(params, tall);
  EXPECT_EQ(got, kExpected) << std::hex << "got 0x" << got;
}

}  // namespace
}  // namespace embody::core
