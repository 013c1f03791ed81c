#include "embody/core/tracking_input.h"

#include <cmath>

namespace embody::core {

std::string_view to_string(InputError error) {
  switch (error) {
    case InputError::ok:
      return "ok";
    case InputError::non_finite_time:
      return "non_finite_time";
    case InputError::bad_valid_mask:
      return "bad_valid_mask";
    case InputError::non_finite_position:
      return "non_finite_position";
    case InputError::position_out_of_range:
      return "position_out_of_range";
    case InputError::non_finite_rotation:
      return "non_finite_rotation";
    case InputError::non_unit_rotation:
      return "non_unit_rotation";
    case InputError::bad_dt:
      return "bad_dt";
    case InputError::not_calibrated:
      return "not_calibrated";
  }
  return "unknown";
}

InputError validate(const Pose& pose, bool is_hmd) {
  const glm::vec3& p = pose.position_ws;
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
    return InputError::non_finite_position;
  }
  if (std::fabs(p.x) > kMaxAbsPositionM || std::fabs(p.y) > kMaxAbsPositionM ||
      std::fabs(p.z) > kMaxAbsPositionM) {
    return InputError::position_out_of_range;
  }
  if (is_hmd && (p.y < kMinHmdHeightM || p.y > kMaxHmdHeightM)) {
    return InputError::position_out_of_range;
  }
  const glm::quat& q = pose.orientation_ws;
  if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w)) {
    return InputError::non_finite_rotation;
  }
  // |norm - 1| <= tolerance  <=>  (1 - tol)² <= norm² <= (1 + tol)²; in double so that huge finite
  // components cannot overflow.
  const double norm2 =
      double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z + double(q.w) * q.w;
  constexpr double kLow = (1.0 - double(kUnitQuatTolerance)) * (1.0 - double(kUnitQuatTolerance));
  constexpr double kHigh = (1.0 + double(kUnitQuatTolerance)) * (1.0 + double(kUnitQuatTolerance));
  if (!(norm2 >= kLow && norm2 <= kHigh)) {
    return InputError::non_unit_rotation;
  }
  return InputError::ok;
}

InputError validate(const TrackingInput& input) {
  if (!std::isfinite(input.time_s)) {
    return InputError::non_finite_time;
  }
  if ((input.valid_mask & ~kAllValid) != 0) {
    return InputError::bad_valid_mask;
  }
  if ((input.valid_mask & kHmdValid) != 0) {
    if (const InputError e = validate(input.hmd, true); e != InputError::ok) {
      return e;
    }
  }
  if ((input.valid_mask & kLeftValid) != 0) {
    if (const InputError e = validate(input.left_controller, false); e != InputError::ok) {
      return e;
    }
  }
  if ((input.valid_mask & kRightValid) != 0) {
    if (const InputError e = validate(input.right_controller, false); e != InputError::ok) {
      return e;
    }
  }
  return InputError::ok;
}

}  // namespace embody::core
