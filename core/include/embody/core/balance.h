// The paper's balance and step maths as pure functions (Algorithms 1-4), used by BodySolver and
// tested on their own. All positions are world space, metres; +Y is up.
#pragma once

#include <cstdint>

#include <glm/vec3.hpp>

namespace embody::core {

// A side of the body, the avatar's own left or right: of the feet, and of the arms and hands.
enum class Side : std::uint8_t { left = 0, right = 1 };
// The feet's side, as the paper's Algorithms 1-2 name the dynamic and static foot.
using Foot = Side;

// Signed angle in (-π, π] from `from` to `to`, both projected on the ground plane, counted
// counter-clockwise seen from above (positive = `to` is to the left of `from`). Returns 0 when
// either projection has zero length.
float signed_angle_about_up(const glm::vec3& from, const glm::vec3& to);

// Unsigned angle in [0, π] between `v` and +Y (θ of Algorithm 1). 0 for a zero vector.
float angle_from_up(const glm::vec3& v);

// Algorithm 1: which foot is F_D (dynamic) for the imbalance angle φ (rad). φ in [0°, 90°] and
// (90°, 180°] pick the left foot; [-90°, 0°) and [-180°, -90°) the right foot. Precondition: φ
// finite.
Foot dynamic_foot_for_phi(float phi_rad);

// Algorithm 3's stated intent (Q is where COP should end up; read literally, its
// "Target = Q + (-Direction)" lands on the static foot): the reflection of the static foot through
// Q, on the ground (y = ground_y): target = 2Q - P_static.
glm::vec3 step_target(const glm::vec3& static_foot_ws, const glm::vec3& q_ws, float ground_y_m);

// Quadratic Bézier of §2.4: (1-t)² P0 + 2(1-t)t P1 + t² P2, t in [0, 1].
glm::vec3 quadratic_bezier(const glm::vec3& p0, const glm::vec3& p1, const glm::vec3& p2, float t);

// §2.4.1: step_length_factor·|step| + hmd_speed_factor·|HMD speed|, raised to at least
// 1 / max_step_duration_s so that a step always ends within max_step_duration_s.
float step_speed_modifier(float step_length_m, float hmd_speed_mps, float step_length_factor,
                          float hmd_speed_factor, float max_step_duration_s);

// What the balance test reads from a posed body (§2.1-2.3, Algorithm 1 lines 1-3).
struct BalanceState {
  glm::vec3 com_ws{0.f};    // centre of mass
  glm::vec3 cop_ws{0.f};    // centre of pressure: the feet's midpoint on the ground
  glm::vec3 q_ws{0.f};      // the COM on the ground
  float theta_rad = 0.f;    // angle(COP -> COM, up)
  float phi_rad = 0.f;      // signed angle from ImF (the body's heading) to ImD (COP -> Q)
  bool imbalanced = false;  // theta_rad > theta_trigger_rad
};

// θ, φ, Q and the imbalance flag for the COM and COP (world space) of a body facing the unit
// horizontal `heading_ws`, on a floor at `ground_y_m`.
BalanceState measure_balance(const glm::vec3& com_ws, const glm::vec3& cop_ws,
                             const glm::vec3& heading_ws, float ground_y_m,
                             float theta_trigger_rad);

}  // namespace embody::core
