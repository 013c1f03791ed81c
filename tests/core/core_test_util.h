// Scripted inputs shared by the core tests.
#pragma once

#include <cmath>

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
