// Limbs: the fourth stage of BodySolver::step. It poses every joint in world space on what the
// earlier stages decided: the spine along the pelvis -> neck line (trunk stage), the arms by
// two-bone IK from the shoulders to the wrists (tracking filter), the legs by two-bone IK from the
// hip joints to the ankles above the feet (gait stage). The paper moves the arms "via IK [8]" and
// the legs with physics joints (§2); docs/solver.md, "Deviations from the paper", says why the
// legs are IK here.
//
//   Limbs limbs;
//   limbs.reset();                                    // at calibration
//   const std::uint8_t unreachable =
//       limbs.pose(params, body, dt_s, frame, trunk_pose, targets, first_tick, out.world);
//
// The only state is the low-passed elbow poles ([embody] elbow_pole_tau_s). Never allocates.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "embody/core/balance.h"
#include "embody/core/skeleton.h"
#include "embody/core/solver_params.h"
#include "embody/core/tracking_filter.h"
#include "embody/core/trunk.h"

namespace embody::core {

struct JointTransform {
  glm::vec3 position{0.f};                 // metres
  glm::quat rotation{1.f, 0.f, 0.f, 0.f};  // unit
};

// Bits of the mask Limbs::pose returns (SolveOutput::ik_unreachable_mask): that limb's target was
// out of reach this tick.
inline constexpr std::uint8_t kIkLeftArm = 1u << 0;
inline constexpr std::uint8_t kIkRightArm = 1u << 1;
inline constexpr std::uint8_t kIkLeftLeg = 1u << 2;
inline constexpr std::uint8_t kIkRightLeg = 1u << 3;

// The fixed elbow pole, in the chest's frame (+X the avatar's left for the left arm, mirrored for
// the right; +Y up; +Z forward): down, back and a little out, where a relaxed elbow points. Its
// length is 1.2329; only its part across the shoulder-wrist line matters.
inline constexpr float kElbowPoleOut = 0.4f;
inline constexpr float kElbowPoleDown = 1.f;
inline constexpr float kElbowPoleBack = 0.6f;

// The calibrated body the limbs read (rest offsets owned by the caller, alive for the call).
struct LimbsBody {
  std::span<const glm::vec3, kJointCount> rest_offsets_ls;  // parent space, metres
  float stature_m = 0.f;
  float upper_arm_m = 0.f, forearm_m = 0.f, thigh_m = 0.f, shank_m = 0.f;
  std::array<float, 2> ankle_above_sole_m{};  // the ankle joint above the sole, by side
};

// What the limbs are posed on this tick, world space.
struct LimbTargets {
  glm::vec3 hips_ws{0.f};                      // the pelvis, after the trunk stage
  glm::vec3 hips_heading_ws{0.f, 0.f, 1.f};    // its heading (unit horizontal)
  std::array<glm::vec3, 2> sole_ws{};          // the feet's ground points under the ankles, by side
  std::array<glm::vec3, 2> foot_heading_ws{};  // where the toes point (unit horizontal), by side
  // [match] The captured knees the legs bend towards; nullptr: the knees point where the foot and
  // the pelvis face.
  const std::array<glm::vec3, 2>* knee_ws = nullptr;
};

class Limbs {
 public:
  void reset() { *this = Limbs{}; }
  // Writes all 22 joints of `world` (hips, spine, chest, upper chest, neck, head, the arms, the
  // legs, the toes) and returns the kIk* bits of the limbs whose target was out of reach. On the
  // first tick after calibration the elbow poles start unfiltered.
  std::uint8_t pose(const SolverParams& params, const LimbsBody& body, float dt_s,
                    const TrackedFrame& frame, const TrunkPose& trunk, const LimbTargets& targets,
                    bool first_tick, std::span<JointTransform, kJointCount> world);

 private:
  std::array<glm::vec3, 2> elbow_pole_ws_{};  // [embody] low-passed elbow poles, by side
};

}  // namespace embody::core
