// tools/eval's solver driver: the measured-body protocol (measure_body, BodyModel::kMeasured).
#include "embody/eval/solve.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "tiny_bvh.h"

namespace embody::eval {
namespace {

using mocap::testing::mb_clip_with_tpose;

Capture tiny_capture() {
  return load_capture(parse_bvh(mb_clip_with_tpose(120), "t"), "t");
}

TEST(MeasureBody, StacksTheTinyCharactersBonesIntoItsUprightHeight) {
  // The tiny MB character (tiny_bvh.h) stands straight: ankles 0.06 m up, shank and thigh 0.42 m,
  // hip joints at 0.90 m, neck at 1.50 m, head joint at 1.62 m, the eyes 2.5 cm above it and
  // 11 cm ahead (CaptureOptions' eye offset).
  const Capture capture = tiny_capture();
  const MeasuredBody body = measure_body(capture, 0.936f);
  EXPECT_NEAR(body.eye_height_m, 1.645, 1e-6);
  const double s = body.stature_m;
  EXPECT_NEAR(s, 1.645 / 0.936, 1e-6);
  const core::HumanoidProportions& p = body.proportions;
  EXPECT_NEAR(p.ankle_height * s, 0.06, 1e-5);
  EXPECT_NEAR(p.knee_height * s, 0.48, 1e-5);
  EXPECT_NEAR(p.hip_height * s, 0.90, 1e-5);
  EXPECT_NEAR(p.neck_height * s, 1.50, 1e-5);
  EXPECT_NEAR(p.chin_height * s, 1.62, 1e-5);
  EXPECT_NEAR(p.shoulder_height * s, 1.48, 1e-5);  // the arm joints 2 cm below the neck joint
  EXPECT_NEAR(p.shoulder_width * s, 0.36, 1e-5);
  EXPECT_NEAR(p.hip_width * s, 0.40, 1e-5);  // twice the 0.2 m between the hip joints
  EXPECT_NEAR(p.upper_arm_length * s, 0.28, 1e-5);
  EXPECT_NEAR(p.forearm_length * s, 0.26, 1e-5);
  EXPECT_NEAR(p.eye_forward * s, 0.11, 1e-5);
  // The rest foot runs 0.7 ankle heights down and 0.55 foot lengths forward to the toe joint,
  // which is 0.134 m (6 cm down, 12 cm forward) from the ankle.
  EXPECT_NEAR(std::hypot(0.7 * p.ankle_height * s, 0.55 * p.foot_length * s),
              std::hypot(0.06, 0.12), 1e-5);
  EXPECT_TRUE(core::valid(p));
}

TEST(MeasureBody, RefusesACaptureWithoutTicks) {
  Capture empty;
  empty.name = "empty";
  EXPECT_THROW(measure_body(empty, 0.936f), std::invalid_argument);
}

TEST(SolveCapture, TheMeasuredBodyHasTheSubjectsLegsTheCalibratedOneItsOwn) {
  const Capture capture = tiny_capture();
  core::SolverParams params = core::SolverParams::embody();
  params.leg_slack_ratio = 0.f;  // embody()'s slack would add half of itself to each thigh
  const auto thigh = [](const std::vector<JointPositions>& solved) {
    return glm::length(solved.back()[kLeftHip] - solved.back()[kLeftKnee]);
  };
  const std::vector<JointPositions> measured = solve_capture(capture, params, BodyModel::kMeasured);
  const std::vector<JointPositions> calibrated = solve_capture(capture, params);
  ASSERT_EQ(measured.size(), capture.joints.size());
  EXPECT_NEAR(thigh(measured), 0.42, 1e-3);
  // The default humanoid for a 1.645 m eye height: 1.757 m tall, thigh (0.550 - 0.290) H.
  EXPECT_NEAR(thigh(calibrated), (0.550 - 0.290) * 1.645 / 0.936, 1e-3);
  std::printf("tiny character thigh: captured 0.420 m, measured body %.3f m, calibrated %.3f m\n",
              thigh(measured), thigh(calibrated));
}

}  // namespace
}  // namespace embody::eval
