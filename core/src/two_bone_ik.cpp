#include "embody/core/two_bone_ik.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace embody::core {
namespace {

// A unit vector perpendicular to `axis` (unit), chosen deterministically.
glm::vec3 any_perpendicular(const glm::vec3& axis) {
  const glm::vec3 helper =
      std::fabs(axis.y) < 0.9f ? glm::vec3(0.f, 1.f, 0.f) : glm::vec3(0.f, 0.f, 1.f);
  return glm::normalize(glm::cross(axis, helper));
}

}  // namespace

// Law of cosines on the triangle root-mid-end (e.g. Lander, "Oh My God, I Inverted Kine!",
// Game Developer 1998): with d = |root->end|, the mid joint lies at distance
// a = (upper² + d² - lower²) / (2d) along root->end and h = sqrt(upper² - a²) off it, towards the
// pole.
TwoBoneIkResult solve_two_bone_ik(const glm::vec3& root_ws, const glm::vec3& target_ws,
                                  float upper_m, float lower_m, const glm::vec3& pole_dir_ws,
                                  const glm::vec3& fallback_axis_ws, float tolerance_m) {
  TwoBoneIkResult result;
  const glm::vec3 to_target = target_ws - root_ws;
  const float distance = glm::length(to_target);
  glm::vec3 axis;
  if (distance > 1e-6f) {
    axis = to_target / distance;
  } else {
    const float fallback_length = glm::length(fallback_axis_ws);
    axis = fallback_length > 1e-6f ? fallback_axis_ws / fallback_length : glm::vec3(0.f, -1.f, 0.f);
  }
  const float max_reach = upper_m + lower_m;
  const float min_reach = std::fabs(upper_m - lower_m);
  result.reached = distance <= max_reach + tolerance_m && distance >= min_reach - tolerance_m;
  // Stay a hair inside the reachable range so the mid joint is well defined.
  const float reach = std::clamp(distance, min_reach + 1e-5f, max_reach - 1e-5f);

  glm::vec3 bend = pole_dir_ws - axis * glm::dot(pole_dir_ws, axis);
  const float bend_length = glm::length(bend);
  bend = bend_length > 1e-6f ? bend / bend_length : any_perpendicular(axis);

  const float along = (upper_m * upper_m + reach * reach - lower_m * lower_m) / (2.f * reach);
  const float off = std::sqrt(std::max(upper_m * upper_m - along * along, 0.f));
  result.mid_ws = root_ws + axis * along + bend * off;
  result.end_ws = result.reached ? target_ws : root_ws + axis * reach;
  return result;
}

}  // namespace embody::core
