#include "embody/core/tracking_filter.h"

#include <cmath>

#include <glm/geometric.hpp>

#include <embody_test_matchers.h>

#include "core_test_util.h"

namespace embody::core {
namespace {

using test::standing_input;
constexpr float kDt = 1.f / 60.f;

TEST(TrackingFilter, AControllerThatLosesTrackingKeepsItsLastPoseAndReportsTheLossOnce) {
  TrackingFilter filter;
  filter.reset(standing_input(), 0.07f);
  const SolverParams params = SolverParams::seed();
  TrackingInput in = standing_input();
  in.left_controller.position_ws += glm::vec3(0.f, 0.3f, 0.f);
  filter.update(params, kDt, in);
  const glm::vec3 held = in.left_controller.position_ws;
  in.left_controller.position_ws = {9.f, 9.f, 9.f};  // garbage while untracked
  in.valid_mask = kHmdValid | kRightValid;
  EXPECT_TRUE(filter.update(params, kDt, in).lost);
  EXPECT_FALSE(filter.update(params, kDt, in).lost);
  EXPECT_EQ(filter.frame().left.position_ws, held);
  EXPECT_EQ(filter.frame().valid_mask, kHmdValid | kRightValid);
}

TEST(TrackingFilter, TheWristSitsBehindTheGripAlongItsPlusZ) {
  TrackingFilter filter;
  const TrackingInput in = standing_input();
  filter.reset(in, 0.07f);
  const TrackedFrame& f = filter.update(SolverParams::seed(), kDt, in);
  // The grips face -Z (the user faces -Z): the wrist is 7 cm towards +Z, behind the grip.
  EXPECT_NEAR(f.wrist_ws[0].z - in.left_controller.position_ws.z, 0.07f, 1e-6f);
  EXPECT_NEAR(f.wrist_ws[1].z - in.right_controller.position_ws.z, 0.07f, 1e-6f);
}

TEST(TrackingFilter, TheSeedsHmdSpeedIsTheRawFrameDifference) {
  TrackingFilter filter;
  filter.reset(standing_input(), 0.07f);
  const TrackedFrame& f =
      filter.update(SolverParams::seed(), kDt, standing_input(0.f, -1.2f * kDt));
  EXPECT_NEAR(f.hmd_speed_mps, 1.2f, 1e-3f);
}

TEST(TrackingFilter, AHorizontalSpeedIgnoresNoddingAndTheFilterSmoothsASpike) {
  SolverParams params = SolverParams::embody();
  ASSERT_TRUE(params.hmd_speed_horizontal);
  ASSERT_GT(params.hmd_speed_filter_tau_s, 0.f);
  TrackingFilter filter;
  filter.reset(standing_input(), params.grip_to_wrist_m);
  // Nodding: the HMD goes 5 cm down and up, never sideways.
  for (int tick = 0; tick < 30; ++tick) {
    const float dip = 0.05f * std::sin(0.2f * float(tick));
    EXPECT_EQ(filter.update(params, kDt, standing_input(0.f, 0.f, 0.f, 1.63f - dip)).hmd_speed_mps,
              0.f);
  }
  // One tick's 10 cm jump reads as far less than 6 m/s.
  const TrackedFrame& f = filter.update(params, kDt, standing_input(0.1f, 0.f));
  EXPECT_GT(f.hmd_speed_mps, 0.f);
  EXPECT_LT(f.hmd_speed_mps, 1.f);
}

TEST(TrackingFilter, LookingStraightDownStillGivesAUnitHorizontalHeading) {
  TrackingFilter filter;
  filter.reset(standing_input(), 0.07f);
  TrackingInput in = standing_input();
  in.hmd.orientation_ws = glm::angleAxis(-1.5707963f, glm::vec3(1.f, 0.f, 0.f));
  const glm::vec3 heading = filter.update(SolverParams::seed(), kDt, in).body_heading_ws;
  EXPECT_EQ(heading.y, 0.f);
  EXPECT_NEAR(glm::length(heading), 1.f, 1e-5f);
  EXPECT_LT(heading.z, -0.99f);  // still facing -Z: the HMD's up points forward
}

TEST(TrackingFilter, TheHeadingTurnsWithTheHmd) {
  TrackingFilter filter;
  filter.reset(standing_input(), 0.07f);
  // A quarter turn left (CCW from above) from facing -Z faces -X.
  const glm::vec3 heading =
      filter.update(SolverParams::seed(), kDt, standing_input(0.f, 0.f, 1.5707963f))
          .body_heading_ws;
  EXPECT_NEAR(heading.x, -1.f, 1e-5f);
  EXPECT_NEAR(heading.z, 0.f, 1e-5f);
}

}  // namespace
}  // namespace embody::core
