// The match gait inside BodySolver: it plays the motion the headset shows, holds planted feet,
// blends jumps, scales to the avatar, and is deterministic.
#include <cmath>
#include <cstring>

#include <embody_test_matchers.h>

#include <embody/core/body_solver.h>

#include "match_test_util.h"

namespace embody::core {
namespace {

using test::standing_input;

struct Matched {
  MotionDatabaseStorage storage = test::synthetic_database();
  MotionDatabase db = storage.view();
  BodySolver solver;
  explicit Matched(float eye_height_m = test::kEyeHeightM,
                   SolverParams params = SolverParams::match()) {
    solver.set_motion_database(&db);
    EXPECT_EQ(solver.calibrate(BodyProfile::average_male(), params,
                               standing_input(0.f, 0.f, 0.f, eye_height_m)),
              CalibrationError::ok);
  }
};

// The synthetic walk's HMD (as the database's walking clip has it) at tick i.
TrackingInput walking_input(int tick, float speed_mps, float eye_height_m = test::kEyeHeightM) {
  const float t = float(tick) / 60.f;
  TrackingInput in = standing_input(0.f, -speed_mps * t, 0.f, eye_height_m);
  in.hmd.position_ws.y += 0.02f * std::sin(t * 4.f * 3.14159265f) * std::fabs(speed_mps);
  in.left_controller.position_ws.y = in.hmd.position_ws.y - 0.78f;
  in.right_controller.position_ws.y = in.hmd.position_ws.y - 0.78f;
  return in;
}

TEST(MatchGait, CalibrationRefusesTheMatchGaitWithoutADatabase) {
  BodySolver solver;
  EXPECT_EQ(solver.calibrate(BodyProfile::average_male(), SolverParams::match(), standing_input()),
            CalibrationError::no_motion_database);
  EXPECT_FALSE(solver.calibrated());
  const MotionDatabase empty;
  solver.set_motion_database(&empty);
  EXPECT_EQ(solver.calibrate(BodyProfile::average_male(), SolverParams::match(), standing_input()),
            CalibrationError::no_motion_database);
  EXPECT_EQ(to_string(CalibrationError::no_motion_database), "no_motion_database");
}

TEST(MatchGait, AFootComesDownWithHalfTheCandidatesAndGoesUpOnlyWithTheReleaseShare) {
  // Released: half of the 8 candidates with the foot down plant it, whatever the release share.
  EXPECT_TRUE(match_foot_down(false, 0.5f, 1.f));
  EXPECT_FALSE(match_foot_down(false, 0.375f, 1.f));
  EXPECT_TRUE(match_foot_down(false, 0.5f, 0.75f));
  // Planted, all must lift it (the default): one candidate down keeps it down.
  EXPECT_TRUE(match_foot_down(true, 0.125f, 1.f));
  EXPECT_FALSE(match_foot_down(true, 0.f, 1.f));
  // Three quarters: 6 of 8 up release it, 5 do not.
  EXPECT_FALSE(match_foot_down(true, 0.25f, 0.75f));
  EXPECT_TRUE(match_foot_down(true, 0.375f, 0.75f));
  // A half: the majority up releases it, a tie keeps it down.
  EXPECT_FALSE(match_foot_down(true, 0.375f, 0.5f));
  EXPECT_TRUE(match_foot_down(true, 0.5f, 0.5f));
}

TEST(MatchGait, ManyAvatarsSearchPhasesSpreadOverTheTicksOfOneInterval) {
  // 0.1 s at 60 Hz is 6 ticks: avatars 0..5 take a sixth each, the seventh starts over.
  for (int i = 0; i < 6; ++i) {
    EXPECT_FLOAT_EQ(match_search_phase(i, 0.1f, 1.f / 60.f), float(i) / 6.f);
  }
  EXPECT_FLOAT_EQ(match_search_phase(6, 0.1f, 1.f / 60.f), 0.f);
  EXPECT_FLOAT_EQ(match_search_phase(8, 0.1f, 1.f / 90.f), 8.f / 9.f);  // 9 ticks at 90 Hz
  EXPECT_FLOAT_EQ(match_search_phase(5, 0.001f, 1.f / 60.f), 0.f);      // under a tick: one phase
}

TEST(MatchGait, StandingPlaysTheStandingClipWithBothFeetPlanted) {
  Matched m;
  SolveOutput out;
  for (int tick = 0; tick < 120; ++tick) {
    ASSERT_EQ(m.solver.step(1.f / 60.f, standing_input(), out), InputError::ok);
  }
  EXPECT_LT(m.solver.match_gait().frame(), test::kWalkClipStart);
  EXPECT_EQ(out.feet[0].state, FootState::planted);
  EXPECT_EQ(out.feet[1].state, FootState::planted);
  EXPECT_TRUE(test::all_finite(out));
}

TEST(MatchGait, WalkingPlaysTheWalkAndPlantedFeetNeverSlide) {
  Matched m;
  SolveOutput out;
  std::array<glm::vec3, 2> planted_at{};
  std::array<bool, 2> was_planted{};
  int walk_ticks = 0, landings = 0, planted_ticks = 0;
  for (int tick = 0; tick < 240; ++tick) {
    ASSERT_EQ(m.solver.step(1.f / 60.f, walking_input(tick, 1.2f), out), InputError::ok);
    const int frame = m.solver.match_gait().frame();
    walk_ticks += frame >= test::kWalkClipStart && frame < test::kBackwardsClipStart;
    for (int s = 0; s < 2; ++s) {
      const bool planted = out.feet[s].state == FootState::planted;
      if (planted && was_planted[s]) {
        // Held by IK where it was put down: not a millimetre of slide.
        EXPECT_VEC3_NEAR(out.feet[s].position_ws, planted_at[s], 1e-6f);
        ++planted_ticks;
      }
      if (planted && !was_planted[s]) {
        planted_at[s] = out.feet[s].position_ws;
      }
      was_planted[s] = planted;
    }
    for (int e = 0; e < out.event_count; ++e) {
      landings += out.events[e].kind == StepEventKind::step_landed;
    }
  }
  EXPECT_GT(walk_ticks, 200);  // after the first search or two, the walking clip
  EXPECT_GE(landings, 5);      // 4 s at two steps a second
  EXPECT_GT(planted_ticks, 150);
  // The feet came along: both within a stride of the pelvis.
  for (int s = 0; s < 2; ++s) {
    EXPECT_LT(glm::length(glm::vec2(out.feet[s].position_ws.x - out.world[0].position.x,
                                    out.feet[s].position_ws.z - out.world[0].position.z)),
              0.8f);
  }
}

TEST(MatchGait, TheStageHoldsAPlantedFootsAnkleAndToesWhereItLanded) {
  // The gait stage alone: while a foot is planted its ankle and toe targets do not move at all
  // (the frame played on may turn its foot; the planted one keeps the direction it landed with).
  const MotionDatabaseStorage storage = test::synthetic_database();
  const MotionDatabase db = storage.view();
  const SolverParams params = SolverParams::match();
  MatchGait gait;
  const TrackingInput first = walking_input(0, 1.2f);
  gait.reset(test::kEyeHeightM, 0.f, first.hmd.position_ws, first.hmd.orientation_ws,
             first.left_controller.position_ws, first.right_controller.position_ws,
             {glm::vec3(-0.1f, 0.f, 0.f), glm::vec3(0.1f, 0.f, 0.f)});
  MatchGaitOutput out, before;
  int held_ticks = 0;
  for (int tick = 1; tick < 240; ++tick) {
    const TrackingInput in = walking_input(tick, 1.2f);
    gait.step(db, params, 1.f / 60.f, in.hmd.position_ws, in.hmd.orientation_ws,
              in.left_controller.position_ws, in.right_controller.position_ws, false, out);
    for (std::size_t s = 0; s < 2; ++s) {
      if (tick > 1 && out.planted[s] && before.planted[s]) {
        ASSERT_EQ(out.ankle_ws[s], before.ankle_ws[s]);
        ASSERT_EQ(out.toe_ws[s], before.toe_ws[s]);
        ++held_ticks;
      }
    }
    before = out;
  }
  EXPECT_GT(held_ticks, 150);
}

TEST(MatchGait, TheFirstTickAfterAResetReadsNoVelocityFromTheCalibrationPose) {
  // Calibrated standing at the origin; by the first tick the user stands 10 cm to the side, still.
  // A history running from the calibration pose would read a 6 m/s sideways burst, a motion no
  // clip has, and drop the legs towards the standing fallback.
  const MotionDatabaseStorage storage = test::synthetic_database();
  const MotionDatabase db = storage.view();
  const SolverParams params = SolverParams::match();
  const TrackingInput calibration = standing_input();
  const TrackingInput moved = standing_input(0.1f);
  MatchGait gait;
  gait.reset(test::kEyeHeightM, 0.f, calibration.hmd.position_ws, calibration.hmd.orientation_ws,
             calibration.left_controller.position_ws, calibration.right_controller.position_ws,
             {glm::vec3(-0.1f, 0.f, 0.f), glm::vec3(0.1f, 0.f, 0.f)});
  MatchGaitOutput out;
  float lowest_trust = 1.f;
  for (int tick = 0; tick < 30; ++tick) {
    gait.step(db, params, 1.f / 60.f, moved.hmd.position_ws, moved.hmd.orientation_ws,
              moved.left_controller.position_ws, moved.right_controller.position_ws, false, out);
    lowest_trust = std::min(lowest_trust, gait.trust());
  }
  EXPECT_GT(lowest_trust, 0.9f);
  EXPECT_LT(gait.frame(), test::kWalkClipStart);  // the standing clip
}

TEST(MatchGait, AJumpToAnotherClipIsBlendedNotPopped) {
  // Stand, then walk, then stand: every switch of clip is inertialized.
  for (const float halflife : {0.f, 0.1f}) {
    SolverParams params = SolverParams::match();
    params.match_blend_halflife_s = halflife;
    params.match_pelvis_share = 1.f;  // the matched pelvis alone: what the inertialization moves
    Matched m(test::kEyeHeightM, params);
    SolveOutput out;
    float largest_jump = 0.f;
    glm::vec3 previous{0.f};
    for (int tick = 0; tick < 300; ++tick) {
      const TrackingInput in = tick < 60    ? standing_input()
                               : tick < 240 ? walking_input(tick - 60, 1.2f)
                                            : walking_input(180, 1.2f);
      ASSERT_EQ(m.solver.step(1.f / 60.f, in, out), InputError::ok);
      // The pelvis relative to the head: what the match decides (the head itself moves).
      const glm::vec3 pelvis = out.world[0].position - in.hmd.position_ws;
      if (tick > 0) {
        largest_jump = std::max(largest_jump, glm::length(pelvis - previous));
      }
      previous = pelvis;
    }
    EXPECT_GE(m.solver.match_gait().jumps(), 2u);
    if (halflife > 0.f) {
      EXPECT_LT(largest_jump, 0.02f);  // 2 cm per tick at most
    } else {
      EXPECT_GT(largest_jump, 0.04f);  // the synthetic clips' pelvis poses differ by ~5-8 cm
    }
  }
}

// The hip joints' midpoint after 30 standing ticks.
float standing_pelvis_height(float eye_height_m, float pelvis_share) {
  SolverParams params = SolverParams::match();
  params.match_pelvis_share = pelvis_share;
  Matched m(eye_height_m, params);
  SolveOutput out;
  for (int tick = 0; tick < 30; ++tick) {
    EXPECT_EQ(m.solver.step(1.f / 60.f, standing_input(0.f, 0.f, 0.f, eye_height_m), out),
              InputError::ok);
  }
  return 0.5f * (out.world[index_of(Joint::left_upper_leg)].position.y +
                 out.world[index_of(Joint::right_upper_leg)].position.y);
}

TEST(MatchGait, ThePoseScalesWithTheAvatarsEyeHeight) {
  // The matched pelvis alone: the captured pelvis is 0.72 m below 1.63 m eyes, 0.558 of the eye
  // height up.
  EXPECT_NEAR(standing_pelvis_height(1.3f, 1.f), 1.3f * (1.f - 0.72f / 1.63f), 1e-3f);
  EXPECT_NEAR(standing_pelvis_height(1.8f, 1.f), 1.8f * (1.f - 0.72f / 1.63f), 1e-3f);
}

TEST(MatchGait, TheHipsStandTheirShareOfTheWayFromTheTrunksTargetToTheMatchedPelvis) {
  const float trunk = standing_pelvis_height(1.63f, 0.f);
  const float matched = standing_pelvis_height(1.63f, 1.f);
  ASSERT_GT(std::abs(trunk - matched), 0.01f);  // the two disagree, or the mix shows nothing
  EXPECT_NEAR(standing_pelvis_height(1.63f, 0.5f), 0.5f * (trunk + matched), 1e-3f);
  EXPECT_NEAR(standing_pelvis_height(1.63f, 0.25f), trunk + 0.25f * (matched - trunk), 1e-3f);
}

TEST(MatchGait, AFootLeftFarBehindIsReleasedByEitherGuard) {
  // Only standing in the database: a glide (thumbstick locomotion) finds no walk to play. The
  // frame keeps both feet on the ground, so only the guards move them: the drift from the
  // captured spot, and the paper's balance test (theta_trigger_rad above pi turns it off).
  MotionDatabaseBuilder builder;
  test::add_synthetic_clip(test::synthetic_walk(0.f, 0.f, 2.f), builder);
  const MotionDatabaseStorage storage = builder.build({}, 60.f);
  const MotionDatabase db = storage.view();
  struct Guards {
    float unlock_m, theta_trigger_rad;
  };
  for (const Guards guards : {Guards{100.f, 4.f}, Guards{0.3f, 4.f}, Guards{100.f, 0.17f}}) {
    SolverParams params = SolverParams::match();
    params.match_unlock_m = guards.unlock_m;
    params.theta_trigger_rad = guards.theta_trigger_rad;
    BodySolver solver;
    solver.set_motion_database(&db);
    ASSERT_EQ(solver.calibrate(BodyProfile::average_male(), params, standing_input()),
              CalibrationError::ok);
    SolveOutput out;
    for (int tick = 0; tick < 120; ++tick) {
      ASSERT_EQ(solver.step(1.f / 60.f, standing_input(0.f, -float(tick) / 120.f), out),
                InputError::ok);
    }
    for (int tick = 0; tick < 60; ++tick) {
      ASSERT_EQ(solver.step(1.f / 60.f, standing_input(0.f, -1.f), out), InputError::ok);
    }
    const float behind = std::max(out.feet[0].position_ws.z, out.feet[1].position_ws.z) + 1.f;
    if (guards.unlock_m > 10.f && guards.theta_trigger_rad > 3.2f) {
      EXPECT_GT(behind, 0.9f);  // the feet stayed where the user stood a metre ago
    } else {
      EXPECT_LT(behind, 0.35f);  // they stepped after the user
    }
  }
}

// The drift guard releases a foot left 0.3 m behind: it catches up through the air (an arc topping
// at kArcTopPerGap of its gap), not along the floor, and lands back on it.
TEST(MatchGait, AFootCatchingUpAGapStepsThroughTheAirAndLandsOnTheFloor) {
  MotionDatabaseBuilder builder;
  test::add_synthetic_clip(test::synthetic_walk(0.f, 0.f, 2.f), builder);  // standing only
  const MotionDatabaseStorage storage = builder.build({}, 60.f);
  const MotionDatabase db = storage.view();
  BodySolver solver;
  solver.set_motion_database(&db);
  ASSERT_EQ(solver.calibrate(BodyProfile::average_male(), SolverParams::match(), standing_input()),
            CalibrationError::ok);
  SolveOutput out;
  ASSERT_EQ(solver.step(1.f / 60.f, standing_input(), out), InputError::ok);
  const std::size_t ankles[2] = {std::size_t(index_of(Joint::left_foot)),
                                 std::size_t(index_of(Joint::right_foot))};
  const float standing_y = out.world[ankles[0]].position.y;
  float highest_above = 0.f;
  float largest_rise = 0.f;  // the most an ankle rose in one tick
  float previous_y[2] = {standing_y, standing_y};
  for (int tick = 0; tick < 180; ++tick) {  // a glide of 1 m over 2 s, then still
    const float z = -std::min(1.f, float(tick) / 120.f);
    ASSERT_EQ(solver.step(1.f / 60.f, standing_input(0.f, z), out), InputError::ok);
    for (std::size_t f = 0; f < 2; ++f) {
      const float y = out.world[ankles[f]].position.y;
      highest_above = std::max(highest_above, y - standing_y);
      largest_rise = std::max(largest_rise, y - previous_y[f]);
      previous_y[f] = y;
    }
  }
  EXPECT_GT(highest_above, 0.04f);  // a step clears the floor (an arc topping 0.3 x its gap)
  // It rises over several ticks after leaving the floor, an arc, rather than jumping most of the
  // way to its top at once.
  EXPECT_LT(largest_rise, 0.75f * highest_above) << largest_rise << " m in one tick";
  for (const std::size_t a : ankles) {  // and both feet are down again where the user stands
    EXPECT_NEAR(out.world[a].position.y, standing_y, 0.01f);
    EXPECT_LT(std::fabs(out.world[a].position.z + 1.f), 0.35f);
  }
}

TEST(MatchGait, AMotionNoSubjectOfTheDatabaseDidFallsBackToStanding) {
  MotionDatabaseStorage storage = test::two_subject_database();
  const MotionDatabase db = storage.view();
  const auto trust_after = [&](float speed_mps) {
    BodySolver solver;
    solver.set_motion_database(&db);
    EXPECT_EQ(
        solver.calibrate(BodyProfile::average_male(), SolverParams::match(), standing_input()),
        CalibrationError::ok);
    SolveOutput out;
    for (int tick = 0; tick < 180; ++tick) {
      EXPECT_EQ(solver.step(1.f / 60.f, walking_input(tick, speed_mps), out), InputError::ok);
    }
    EXPECT_TRUE(test::all_finite(out));
    return solver.match_gait().trust();
  };
  EXPECT_GT(trust_after(1.2f), 0.5f);   // walking forward: what both subjects did
  EXPECT_LT(trust_after(-1.0f), 0.2f);  // walking backwards: what neither did
  EXPECT_GT(trust_after(0.f), 0.5f);    // standing
}

using test::fnv1a;

// 10,000 ticks of test::scripted_session (a circle walk, turns, crouches, a controller lost now
// and then) with the match gait on the synthetic database.
std::uint64_t run_scripted_match() {
  Matched m;
  SolveOutput out;
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (int tick = 0; tick < 10000; ++tick) {
    const TrackingInput in = test::scripted_session(tick);
    EXPECT_EQ(m.solver.step(1.f / 60.f, in, out), InputError::ok);
    for (const JointTransform& j : out.world) {
      h = fnv1a(fnv1a(fnv1a(h, j.position.x), j.position.y), j.position.z);
      h = fnv1a(fnv1a(fnv1a(fnv1a(h, j.rotation.x), j.rotation.y), j.rotation.z), j.rotation.w);
    }
    for (const FootOutput& f : out.feet) {
      h = fnv1a(h, float(f.state));
    }
    h = fnv1a(h, float(m.solver.match_gait().frame()));
  }
  return h;
}

// The committed hash of the match preset. It changes whenever the match gait's arithmetic (or the
// synthetic database) changes; update it deliberately and say why in the commit.
TEST(MatchGait, TenThousandScriptedTicksMatchTheCommittedHash) {
  const std::uint64_t first = run_scripted_match();
  EXPECT_EQ(first, run_scripted_match());
  constexpr std::uint64_t kExpected = 0x07658f1a6fa141d7ull;
  EXPECT_EQ(first, kExpected) << std::hex << "got 0x" << first;
}

}  // namespace
}  // namespace embody::core
