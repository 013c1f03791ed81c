// Analytic two-bone IK (law of cosines) with a pole vector, for arms and legs.
#pragma once

#include <cmath>

#include <glm/vec3.hpp>

namespace embody::core {

struct TwoBoneIkResult {
  glm::vec3 mid_ws{0.f};  // elbow / knee
  glm::vec3 end_ws{
      0.f};  // wrist / ankle: the target when reached, else the nearest reachable point
  // False when |target - root| is outside [|upper - lower|, upper + lower] (beyond `tolerance_m`);
  // the chain then points straight at the target (fully extended or fully folded).
  bool reached = true;
};

// Places the middle joint of a chain root -> mid -> end with segment lengths `upper_m`, `lower_m`
// (> 0) so that the end reaches `target_ws`, bending towards `pole_dir_ws` (any length; only its
// component perpendicular to root->target matters). Degenerate inputs: target on the root -> the
// chain points along `fallback_axis_ws`; pole parallel to root->target -> any perpendicular
// direction (deterministic). Never allocates, never fails.
TwoBoneIkResult solve_two_bone_ik(const glm::vec3& root_ws, const glm::vec3& target_ws,
                                  float upper_m, float lower_m, const glm::vec3& pole_dir_ws,
                                  const glm::vec3& fallback_axis_ws, float tolerance_m = 1e-4f);

// [embody] Soft IK (A. Jones, "Soft IK", 2011): the reach a chain of length `chain_m` is given
// for a target `distance_m` away. Closer than `chain_m - softness_m` it is the distance itself;
// beyond, it approaches the full length exponentially (chain - s + s (1 - e^(-(d - chain + s) /
// s))), so the middle joint never snaps straight as the target passes full extension (a knee
// "pop"), at the price of ending up to 1 - 1/e of `softness_m` short when the target is exactly at
// full reach. softness_m <= 0 returns `distance_m`.
inline float soft_reach_m(float distance_m, float chain_m, float softness_m) {
  const float hard = chain_m - softness_m;
  if (softness_m <= 0.f || distance_m <= hard) {
    return distance_m;
  }
  return hard + softness_m * (1.f - std::exp(-(distance_m - hard) / softness_m));
}

}  // namespace embody::core
