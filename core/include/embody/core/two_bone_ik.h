// Analytic two-bone IK (law of cosines) with a pole vector, for arms and legs.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

#include <glm/vec3.hpp>

namespace embody::core {

struct TwoBoneIkResult {
  glm::vec3 mid_ws{0.f};  // elbow / knee
  // Wrist / ankle: the target when reached, else the nearest reachable point.
  glm::vec3 end_ws{0.f};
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

// e^x for x <= 0 with +, -, * and exact steps only (floor, a power of two), so it gives the same
// bits on every x86-64: glibc picks among FMA and non-FMA versions of expf at run time, which may
// differ in the last bit, and the tick must not (docs/solver.md, "Conventions and limits").
// Cody-Waite range reduction to |r| <= ln 2 / 2, then a degree-7 Taylor polynomial (relative
// error below 2e-7, float rounding included), times 2^k built from its bits. Returns 0 below -87
// and for NaN.
inline float exp_of_nonpositive(float x) {
  if (!(x > -87.f)) {
    return 0.f;
  }
  const float k = std::floor(x * 1.44269504f + 0.5f);           // nearest integer to x / ln 2
  const float r = (x - k * 0.693145752f) - k * 1.42860677e-6f;  // ln 2 split in two parts
  const float p =
      1.f +
      r * (1.f + r * (0.5f + r * (1.f / 6.f + r * (1.f / 24.f +
                                                   r * (1.f / 120.f +
                                                        r * (1.f / 720.f + r * (1.f / 5040.f)))))));
  // 2^k from its bits (k >= -126 here, a normal float): exact, and cheaper than ldexpf.
  return p * std::bit_cast<float>(static_cast<std::uint32_t>(static_cast<int>(k) + 127) << 23);
}

// [embody] Soft IK (A. Jones, "Soft IK", 2011): the reach a chain of length `chain_m` is given
// for a target `distance_m` away. Closer than `chain_m - softness_m` it is the distance itself;
// beyond, it approaches the full length exponentially (chain - s + s (1 - e^(-(d - chain + s) /
// s))), so the middle joint never snaps straight as the target passes full extension (a knee
// "pop"), at the price of falling short of a reachable target by up to softness_m / e (37 %),
// the most when the target is exactly at full reach. softness_m <= 0 returns `distance_m`.
inline float soft_reach_m(float distance_m, float chain_m, float softness_m) {
  const float hard = chain_m - softness_m;
  if (softness_m <= 0.f || distance_m <= hard) {
    return distance_m;
  }
  return hard + softness_m * (1.f - exp_of_nonpositive(-(distance_m - hard) / softness_m));
}

}  // namespace embody::core
