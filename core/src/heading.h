// Headings on the ground (unit horizontal vectors, where a +Z axis points) and the yaw rotations
// that turn +Z onto them, without trigonometry: the tick stays bit-exact and cheap. Shared by the
// gait and limbs stages and BodySolver; private to core/src.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

namespace embody::core::heading {

inline const glm::vec3 kUp{0.f, 1.f, 0.f};

// The rotation by the angle a about +Y, from cos a and sin a (no trigonometry): the half-angle
// quaternion is normalize(1 + cos, sin) or, accurately near a half turn, normalize(sin, 1 - cos),
// which is the same rotation.
inline glm::quat yaw_rotation(float c, float s) {
  float w, y;
  if (c >= 0.f) {
    w = 1.f + c;
    y = s;
  } else {
    w = s;
    y = 1.f - c;
  }
  const float inv = 1.f / std::sqrt(w * w + y * y);
  return {w * inv, 0.f, y * inv, 0.f};
}

// The rotation about +Y taking +Z to the unit horizontal vector `heading`.
inline glm::quat heading_rotation(const glm::vec3& heading) {
  return yaw_rotation(heading.z, heading.x);
}

// Normalised lerp between two headings; a half turn (which has no midpoint) turns via the left.
inline glm::vec3 mix_headings(const glm::vec3& a, const glm::vec3& b, float t) {
  glm::vec3 m = a * (1.f - t) + b * t;
  const float length = std::sqrt(m.x * m.x + m.z * m.z);
  if (length < 1e-4f) {
    return glm::vec3(a.z, 0.f, -a.x) * (t < 0.5f ? 1.f : -1.f);
  }
  return {m.x / length, 0.f, m.z / length};
}

// The avatar's left (+X) for a heading (its +Z): the heading turned a quarter clockwise from above.
inline glm::vec3 left_of(const glm::vec3& heading) {
  return {heading.z, 0.f, -heading.x};
}

inline glm::vec3 flat(const glm::vec3& v) {
  return {v.x, 0.f, v.z};
}

inline float smoothstep01(float x) {
  x = std::clamp(x, 0.f, 1.f);
  return x * x * (3.f - 2.f * x);
}

}  // namespace embody::core::heading
