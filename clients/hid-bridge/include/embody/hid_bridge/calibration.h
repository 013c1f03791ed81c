// Per-device offsets from tracking space (_ts, what report_decoder gives) to the room's world space
// (_ws, docs/conventions.md), taken from one standing pose.
//
// The standing pose: stand upright where the avatar should stand, look straight ahead along the
// direction that should become -Z, arms hanging at your sides with the controllers pointing
// forward.
//
// Per device (one profile = one tracking space):
//   - a device that tracks the HMD: yaw about +Y so the HMD looks down -Z, and a translation
//   putting
//     the HMD at x = z = 0 (and at eye_height_m above the floor when given; otherwise the device's
//     own height is trusted, as for any floor-level tracking space);
//   - a device without the HMD but with both hands: yaw so that left -> right hand points +X, the
//     hands' midpoint moved under the HMD (or the origin), and, when an HMD height is known, to
//     kWristToEyeHeightRatio of it (hands hang at the wrist height of the standing body).
// Per point: an orientation offset applied in the device's own frame (a mounting or grip offset) so
// that, in the standing pose, every point's orientation is identity (looking / pointing down -Z, up
// +Y). pose_ws = { R_yaw * p_ts + t,  R_yaw * q_ts * offset }.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "embody/hid_bridge/report_decoder.h"

namespace embody::hid_bridge {

// Wrist height / stature 0.485 and eye height / stature 0.936 (Drillis & Contini 1966, via Winter,
// Biomechanics and Motor Control of Human Movement, 4th ed., Fig. 4.1).
inline constexpr float kWristToEyeHeightRatio = 0.485f / 0.936f;

struct DeviceCalibration {
  std::string profile;            // profile name this belongs to
  float yaw_rad = 0.f;            // rotation about +Y, tracking -> world
  glm::vec3 translation_ws{0.f};  // added after the yaw
  std::array<glm::quat, kPointCount> orientation_offset{
      glm::quat(1.f, 0.f, 0.f, 0.f), glm::quat(1.f, 0.f, 0.f, 0.f),
      glm::quat(1.f, 0.f, 0.f, 0.f)};  // right-multiplied, per point

  PointSample apply(std::size_t point, const PointSample& sample_ts) const noexcept;
};

struct CalibrationOptions {
  std::optional<float> eye_height_m;  // put the HMD at this height (metres above the floor)
  bool orientation_offsets = true;    // false: only yaw and translation
};

// One device's current samples in the standing pose.
struct StandingSample {
  std::string profile;
  PointSamples points;
};

struct CalibrationResult {
  std::vector<DeviceCalibration> devices;  // one per input, same order
  std::string error;                       // empty on success; says which device lacked what
  bool ok() const noexcept { return error.empty(); }
};

// Devices with the HMD are calibrated first, so hands-only devices can be put under it.
CalibrationResult calibrate_standing(const std::vector<StandingSample>& samples,
                                     const CalibrationOptions& options);

// Calibration files (JSON): {"format":"embody-hid-calibration","version":1,"devices":{"<profile>":
// {"yaw_deg":..,"translation_m":[x,y,z],"orientation_offsets":{"hmd":[x,y,z,w],...}}}}.
// Both throw std::runtime_error with the file name on failure (start-up only).
void save_calibration(const std::filesystem::path& path,
                      const std::vector<DeviceCalibration>& devices);
std::vector<DeviceCalibration> load_calibration(const std::filesystem::path& path);

}  // namespace embody::hid_bridge
