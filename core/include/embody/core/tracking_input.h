// What a client reports each tick: the HMD and two controller poses, in world space.
#pragma once

#include <cstdint>
#include <string_view>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

namespace embody::core {

// A tracked pose in world space (OpenXR STAGE / WebXR local-floor: +Y up, -Z forward, metres).
struct Pose {
  glm::vec3 position_ws{0.f};
  glm::quat orientation_ws{1.f, 0.f, 0.f, 0.f};  // unit; identity looks down -Z
};

// Validity bits of TrackingInput::valid_mask (docs/conventions.md: hmd, left, right).
inline constexpr std::uint8_t kHmdValid = 1u << 0;
inline constexpr std::uint8_t kLeftValid = 1u << 1;
inline constexpr std::uint8_t kRightValid = 1u << 2;
inline constexpr std::uint8_t kAllValid = kHmdValid | kLeftValid | kRightValid;

// Range accepted for every tracked position component: a room-scale play space (metres).
inline constexpr float kMaxAbsPositionM = 1000.f;
// Height range accepted for the HMD (metres above the floor).
inline constexpr float kMinHmdHeightM = -1.f;
inline constexpr float kMaxHmdHeightM = 4.f;
// Quaternions whose norm differs from 1 by more than this are rejected (docs/conventions.md).
inline constexpr float kUnitQuatTolerance = 1e-3f;

struct TrackingInput {
  double time_s = 0.0;    // client time of the sample; informational, must be finite
  Pose hmd;               // eye centre of the headset
  Pose left_controller;   // grip pose of the left controller
  Pose right_controller;  // grip pose of the right controller
  // Which poses are tracked this tick. Poses whose bit is clear are ignored (not validated) and the
  // solver holds or relaxes that part of the body; a bit clearing is a tracking loss (Algorithm 5).
  std::uint8_t valid_mask = kAllValid;
};

enum class InputError : std::uint8_t {
  ok = 0,
  non_finite_time,        // time_s is NaN or Inf
  bad_valid_mask,         // bits other than 0..2 set: send only kHmdValid|kLeftValid|kRightValid
  non_finite_position,    // a valid pose's position has NaN or Inf
  position_out_of_range,  // |x|,|y|,|z| > kMaxAbsPositionM, or HMD y outside [-1, 4] m
  non_finite_rotation,    // a valid pose's quaternion has NaN or Inf
  non_unit_rotation,      // a valid pose's quaternion norm differs from 1 by more than 1e-3
  bad_dt,                 // BodySolver::step: dt_s not finite or outside (0, 0.25] s
  not_calibrated,         // BodySolver::step before a successful BodySolver::calibrate
};
std::string_view to_string(InputError error);

// Checks every pose whose valid bit is set (and the time and mask). Cheap; never allocates.
InputError validate(const TrackingInput& input);
// Checks one pose (used by validate). `is_hmd` adds the HMD height range.
InputError validate(const Pose& pose, bool is_hmd);

}  // namespace embody::core
