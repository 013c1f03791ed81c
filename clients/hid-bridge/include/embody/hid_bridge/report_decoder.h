// Decodes one HID input report with a profile into up to three point samples in the *tracking
// space* (_ts): the protocol's axes and units (right-handed, +Y up, -Z forward, metres) but the
// device's own origin and heading. calibration.h maps tracking space to world space (_ws).
// Never throws, never allocates: called for every report.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "embody/hid_bridge/profile.h"

namespace embody::hid_bridge {

struct PointSample {
  bool valid = false;
  glm::vec3 position_ts{0.f};                    // metres; zero when the profile has no position
  glm::quat orientation_ts{1.f, 0.f, 0.f, 0.f};  // unit; identity looks down -Z
};
using PointSamples = std::array<PointSample, kPointCount>;

enum class ReportStatus : std::uint8_t {
  kOk = 0,
  kWrongReportId,  // a report of another id (devices interleave several): ignored, not an error
  kTooShort,       // fewer bytes than the profile's report.size
};
std::string_view to_string(ReportStatus status) noexcept;

// A decoded quaternion whose norm is further than this from 1 is garbage (the point is marked
// invalid); closer ones are normalised (integer quaternions are off by their quantisation).
inline constexpr float kQuaternionNormSlack = 0.05f;
// Positions beyond this many metres on any axis are garbage (the protocol's kMaxPositionAbsM).
inline constexpr float kMaxTrackingPositionAbsM = 32.f;

// Fills every point of `out` (points the profile lacks, or whose valid bit is clear, or that decode
// to NaN/Inf, a zero or far-from-unit quaternion or an out-of-range position come out invalid).
// On a status other than kOk `out` is left untouched.
ReportStatus decode_report(const Profile& profile, std::span<const std::uint8_t> report,
                           PointSamples& out) noexcept;

// Device axes -> protocol axes. Positions: p'[i] = sign[i] * p[source[i]]. Rotations: the vector
// part of a quaternion is an axial vector, so v' = det * (the same mapping), w unchanged; for a
// left-handed device frame (det = -1) this is the reflected rotation M R M^T.
glm::vec3 map_position(const AxisMap& map, const glm::vec3& device) noexcept;
glm::quat map_rotation(const AxisMap& map, const glm::quat& device) noexcept;

// Euler angles (radians) about device axes axes[0], axes[1], axes[2], applied intrinsically.
glm::quat euler_to_quat(const std::array<std::uint8_t, 3>& axes,
                        const std::array<double, 3>& angles_rad) noexcept;

}  // namespace embody::hid_bridge
