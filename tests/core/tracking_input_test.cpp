#include "embody/core/tracking_input.h"

#include <cmath>
#include <limits>

#include <embody_test_matchers.h>

namespace embody::core {
namespace {

TrackingInput good_input() {
  TrackingInput in;
  in.hmd.position_ws = {0.f, 1.6f, 0.f};
  in.left_controller.position_ws = {-0.2f, 1.f, -0.2f};
  in.right_controller.position_ws = {0.2f, 1.f, -0.2f};
  return in;
}

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(Validation, AcceptsAnOrdinaryPose) {
  EXPECT_EQ(validate(good_input()), InputError::ok);
}

TEST(Validation, RejectsNanPosition) {
  TrackingInput in = good_input();
  in.left_controller.position_ws.y = kNan;
  EXPECT_EQ(validate(in), InputError::non_finite_position);
}

TEST(Validation, RejectsInfinitePosition) {
  TrackingInput in = good_input();
  in.hmd.position_ws.x = -kInf;
  EXPECT_EQ(validate(in), InputError::non_finite_position);
}

TEST(Validation, RejectsPositionOutsideThePlaySpace) {
  TrackingInput in = good_input();
  in.right_controller.position_ws.z = 1001.f;
  EXPECT_EQ(validate(in), InputError::position_out_of_range);
}

TEST(Validation, RejectsHmdBelowTheFloorRange) {
  TrackingInput in = good_input();
  in.hmd.position_ws.y = -1.5f;
  EXPECT_EQ(validate(in), InputError::position_out_of_range);
}

TEST(Validation, RejectsNanRotation) {
  TrackingInput in = good_input();
  in.hmd.orientation_ws.w = kNan;
  EXPECT_EQ(validate(in), InputError::non_finite_rotation);
}

TEST(Validation, RejectsNonUnitQuaternion) {
  TrackingInput in = good_input();
  in.right_controller.orientation_ws = glm::quat(1.002f, 0.f, 0.f, 0.f);
  EXPECT_EQ(validate(in), InputError::non_unit_rotation);
}

TEST(Validation, AcceptsQuaternionWithinTolerance) {
  TrackingInput in = good_input();
  in.right_controller.orientation_ws = glm::quat(1.0009f, 0.f, 0.f, 0.f);
  EXPECT_EQ(validate(in), InputError::ok);
}

TEST(Validation, RejectsZeroQuaternion) {
  TrackingInput in = good_input();
  in.left_controller.orientation_ws = glm::quat(0.f, 0.f, 0.f, 0.f);
  EXPECT_EQ(validate(in), InputError::non_unit_rotation);
}

TEST(Validation, IgnoresGarbageInPosesMarkedUntracked) {
  TrackingInput in = good_input();
  in.left_controller.position_ws = {kNan, kInf, kNan};
  in.left_controller.orientation_ws = glm::quat(0.f, 0.f, 0.f, 0.f);
  in.valid_mask = kHmdValid | kRightValid;
  EXPECT_EQ(validate(in), InputError::ok);
}

TEST(Validation, RejectsUnknownValidityBits) {
  TrackingInput in = good_input();
  in.valid_mask = 0x08;
  EXPECT_EQ(validate(in), InputError::bad_valid_mask);
}

TEST(Validation, RejectsNonFiniteTime) {
  TrackingInput in = good_input();
  in.time_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(validate(in), InputError::non_finite_time);
}

TEST(Validation, EveryErrorHasAName) {
  EXPECT_EQ(to_string(InputError::ok), "ok");
  EXPECT_EQ(to_string(InputError::non_unit_rotation), "non_unit_rotation");
  EXPECT_EQ(to_string(InputError::not_calibrated), "not_calibrated");
  EXPECT_EQ(to_string(InputError::bad_dt), "bad_dt");
}

}  // namespace
}  // namespace embody::core
