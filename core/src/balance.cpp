#include "embody/core/balance.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace embody::core {

float signed_angle_about_up(const glm::vec3& from, const glm::vec3& to) {
  // On the ground plane (x, z) with +Y up, the y component of from x to is positive when `to` is
  // counter-clockwise from `from` seen from above.
  const float cross_y = from.z * to.x - from.x * to.z;
  const float dot = from.x * to.x + from.z * to.z;
  if (cross_y == 0.f && dot == 0.f) {
    return 0.f;
  }
  const float angle = std::atan2(cross_y, dot);
  // atan2 returns [-π, π]; map -π to π so the range is (-π, π].
  return angle <= -3.14159265f ? 3.14159265f : angle;
}

float angle_from_up(const glm::vec3& v) {
  const float horizontal = std::sqrt(v.x * v.x + v.z * v.z);
  if (horizontal == 0.f && v.y == 0.f) {
    return 0.f;
  }
  return std::atan2(horizontal, v.y);
}

Foot dynamic_foot_for_phi(float phi_rad) {
  // Algorithm 1 lines 4-15. The quadrants [0°, 90°] and (90°, 180°] both pick the left foot, the
  // two negative ones the right foot: forward and backward steps differ only in the target.
  constexpr float kQuarter = 1.57079633f;
  if (phi_rad >= 0.f && phi_rad <= kQuarter) {
    return Foot::left;  // forward-left
  }
  if (phi_rad < 0.f && phi_rad >= -kQuarter) {
    return Foot::right;  // forward-right
  }
  if (phi_rad > kQuarter) {
    return Foot::left;  // backward-left
  }
  return Foot::right;  // backward-right
}

glm::vec3 step_target(const glm::vec3& static_foot_ws, const glm::vec3& q_ws, float ground_y_m) {
  glm::vec3 target = 2.f * q_ws - static_foot_ws;
  target.y = ground_y_m;
  return target;
}

glm::vec3 quadratic_bezier(const glm::vec3& p0, const glm::vec3& p1, const glm::vec3& p2, float t) {
  const float u = 1.f - t;
  return (u * u) * p0 + (2.f * u * t) * p1 + (t * t) * p2;
}

float step_speed_modifier(float step_length_m, float hmd_speed_mps, float step_length_factor,
                          float hmd_speed_factor, float max_step_duration_s) {
  const float modifier = step_length_factor * step_length_m + hmd_speed_factor * hmd_speed_mps;
  return std::max(modifier, 1.f / max_step_duration_s);
}

BalanceState measure_balance(const glm::vec3& com_ws, const glm::vec3& cop_ws,
                             const glm::vec3& heading_ws, float ground_y_m,
                             float theta_trigger_rad) {
  BalanceState b;
  b.com_ws = com_ws;
  b.cop_ws = cop_ws;
  b.q_ws = {com_ws.x, ground_y_m, com_ws.z};
  // Algorithm 1 line 1: θ = angle between COP->COM and the inverse of gravity.
  b.theta_rad = angle_from_up(com_ws - cop_ws);
  // Line 2: φ = signed angle from ImF (HMD forward on the ground) to ImD (COP -> Q).
  b.phi_rad = signed_angle_about_up(heading_ws, b.q_ws - cop_ws);
  b.imbalanced = b.theta_rad > theta_trigger_rad;
  return b;
}

}  // namespace embody::core
