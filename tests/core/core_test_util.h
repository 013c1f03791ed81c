// Scripted inputs shared by the core tests.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#include <embody/core/body_solver.h>

namespace embody::core::test {

inline constexpr float kEyeHeightM = 1.63f;

// A user standing at (x, z) facing `yaw_rad` (0 = facing -Z, positive turns left / CCW from above),
// controllers hanging at the sides.
inline TrackingInput standing_input(float x = 0.f, float z = 0.f, float yaw_rad = 0.f,
                                    float eye_height_m = kEyeHeightM) {
  TrackingInput in;
  const glm::quat heading = glm::angleAxis(yaw_rad, glm::vec3(0.f, 1.f, 0.f));
  in.hmd.position_ws = {x, eye_height_m, z};
  in.hmd.orientation_ws = heading;
  in.left_controller.position_ws = in.hmd.position_ws + heading * glm::vec3(-0.22f, -0.78f, 0.05f);
  in.right_controller.position_ws = in.hmd.position_ws + heading * glm::vec3(0.22f, -0.78f, 0.05f);
  in.left_controller.orientation_ws = heading;
  in.right_controller.orientation_ws = heading;
  return in;
}

// A scripted session for the determinism hashes: walk in a circle, turn, crouch, lose and regain
// the left controller for 50 of every 1,000 ticks (60 Hz ticks).
inline TrackingInput scripted_session(int tick) {
  const float t = float(tick) / 60.f;
  const float angle = 0.25f * t;
  TrackingInput in = standing_input(1.5f * std::sin(angle), 1.5f * std::cos(angle) - 1.5f,
                                    -angle + 0.3f * std::sin(0.7f * t),
                                    kEyeHeightM - 0.15f * (1.f + std::sin(0.2f * t)) * 0.5f);
  in.time_s = double(t);
  if (tick % 1000 > 950) {
    in.valid_mask = kHmdValid | kRightValid;
  }
  return in;
}

// One step of FNV-1a over a float's four bytes, for the committed determinism hashes.
inline std::uint64_t fnv1a(std::uint64_t hash, float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  for (int i = 0; i < 4; ++i) {
    hash ^= (bits >> (8 * i)) & 0xffu;
    hash *= 0x100000001b3ull;
  }
  return hash;
}

inline bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
inline bool finite(const glm::quat& q) {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
}

inline bool all_finite(const SolveOutput& out) {
  for (int i = 0; i < kJointCount; ++i) {
    if (!finite(out.world[i].position) || !finite(out.world[i].rotation) ||
        !finite(out.local[i].position) || !finite(out.local[i].rotation)) {
      return false;
    }
  }
  return finite(out.com_ws) && finite(out.cop_ws) && finite(out.q_ws) &&
         std::isfinite(out.theta_rad) && std::isfinite(out.phi_rad);
}

}  // namespace embody::core::test
