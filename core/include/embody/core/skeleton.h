// The humanoid skeleton: 22 VRM 1.0 joints, an editable RawSkeleton and an immutable runtime
// Skeleton built from it (ozz-animation's split), and the default humanoid scaled to a user.
//
// Spaces (docs/conventions.md): rest offsets are in the parent joint's space (`_ls`). The rest pose
// is the VRM T-pose with identity local rotations, so a rest offset is also a model-space vector
// (`_ms`): the avatar faces +Z, its left side is +X, +Y is up, metres.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "embody/core/body_profile.h"

namespace embody::core {

// The 22 joints in wire order (docs/conventions.md, "The humanoid"). The index is the wire index.
enum class Joint : std::uint8_t {
  hips = 0,
  spine,
  chest,
  upper_chest,
  neck,
  head,
  left_shoulder,
  left_upper_arm,
  left_lower_arm,
  left_hand,
  right_shoulder,
  right_upper_arm,
  right_lower_arm,
  right_hand,
  left_upper_leg,
  left_lower_leg,
  left_foot,
  left_toes,
  right_upper_leg,
  right_lower_leg,
  right_foot,
  right_toes,
};

inline constexpr int kJointCount = 22;

// Index of a joint in every per-joint array.
constexpr int index_of(Joint joint) {
  return static_cast<int>(joint);
}

// The VRM 1.0 humanoid bone name of a joint ("hips", "upperChest", "leftLowerLeg", ...).
std::string_view joint_name(Joint joint);

// Parent index of each joint in the canonical humanoid; -1 for the root (hips). Parents always come
// before their children, so one forward pass computes world transforms.
inline constexpr std::int8_t kHumanoidParents[kJointCount] = {
    -1, 0,  1,  2,  3, 4,  // hips, spine, chest, upperChest, neck, head
    3,  6,  7,  8,         // leftShoulder .. leftHand
    3,  10, 11, 12,        // rightShoulder .. rightHand
    0,  14, 15, 16,        // leftUpperLeg .. leftToes
    0,  18, 19, 20,        // rightUpperLeg .. rightToes
};

// The parent of a joint in the canonical humanoid. Precondition: joint != Joint::hips (asserted).
Joint parent_of(Joint joint);

// ---------------------------------------------------------------------------------------------
// Editable description (start-up only; allocates freely).

struct RawJoint {
  std::string name;               // unique, non-empty
  int parent = -1;                // index into RawSkeleton::joints; -1 only for the single root
  glm::vec3 rest_offset_ls{0.f};  // metres, in the parent's space (model space at rest); finite
};

struct RawSkeleton {
  std::vector<RawJoint> joints;  // parents must precede children
};

enum class SkeletonError : std::uint8_t {
  ok = 0,
  empty,              // no joints: add at least the root
  too_many_joints,    // more than kMaxSkeletonJoints
  bad_parent,         // a parent index is out of range or not before its child: reorder joints
  not_single_root,    // zero roots or more than one (-1 parents)
  duplicate_name,     // two joints share a name, or a name is empty
  non_finite_offset,  // a rest offset has NaN or Inf
};
std::string_view to_string(SkeletonError error);

inline constexpr int kMaxSkeletonJoints = 256;

// ---------------------------------------------------------------------------------------------
// Runtime skeleton: immutable, flat arrays, one heap allocation holding parents, offsets and names.
class Skeleton {
 public:
  Skeleton() = default;
  Skeleton(Skeleton&&) noexcept = default;
  Skeleton& operator=(Skeleton&&) noexcept = default;

  int joint_count() const { return joint_count_; }
  std::span<const std::int16_t> parents() const { return {parents_, std::size_t(joint_count_)}; }
  std::span<const glm::vec3> rest_offsets_ls() const {
    return {rest_offsets_ls_, std::size_t(joint_count_)};
  }
  std::string_view name(int joint_index) const;
  // Index of the joint with this name, or -1.
  int find(std::string_view joint_name) const;
  // True when the skeleton has the 22 canonical joints, names and parents in wire order.
  bool is_canonical_humanoid() const;

 private:
  friend SkeletonError build_skeleton(const RawSkeleton& raw, Skeleton& out);
  std::unique_ptr<std::byte[]> storage_;
  int joint_count_ = 0;
  glm::vec3* rest_offsets_ls_ = nullptr;
  std::int16_t* parents_ = nullptr;
  std::uint32_t* name_offsets_ = nullptr;  // joint_count_ + 1 entries into names_
  char* names_ = nullptr;
};

// Validates `raw` and builds `out` (replacing its contents). On error `out` is left unchanged.
SkeletonError build_skeleton(const RawSkeleton& raw, Skeleton& out);

// ---------------------------------------------------------------------------------------------
// The default humanoid scaled to a stature.
//
// Segment lengths are fractions of stature H from Drillis & Contini (1966) as tabulated in
// D. A. Winter, "Biomechanics and Motor Control of Human Movement", 4th ed., Wiley 2009, ch. 4
// Fig. 4.1 (the paper's reference [1]); the trunk is split into de Leva's (1996) upper, middle and
// lower trunk by his segment length ratios. docs/solver.md has the full table.
struct HumanoidProportions {
  // Heights above the floor, fractions of stature.
  float eye_height = 0.936f;       // Winter Fig. 4.1
  float chin_height = 0.870f;      // head joint (skull base, approximated at chin level)
  float shoulder_height = 0.818f;  // acromion; the upper arm joints
  float hip_height = 0.530f;       // greater trochanter ~ hip joint centres; the hips joint
  float knee_height = 0.285f;
  float ankle_height = 0.039f;
  // Widths and lengths, fractions of stature.
  float shoulder_width = 0.259f;  // between the two upper arm joints
  float hip_width = 0.191f;       // Winter gives 0.191 H hip width; hip joints at 0.5 of it
  float upper_arm_length = 0.186f;
  float forearm_length = 0.146f;
  float hand_length = 0.108f;
  float foot_length = 0.152f;
  float eye_forward = 0.055f;  // eyes in front of the head joint (estimate, not in Winter)
  // Shares of the trunk (hip joints to C7) taken by de Leva's upper (C7-xiphoid) and middle
  // (xiphoid-navel) trunk; the lower trunk gets the rest. de Leva 1996 Table 1 lengths: male
  // 242.1 / 215.5 / 145.7 mm, female 228.0 / 205.3 / 181.5 mm.
  float upper_trunk_share = 0.401f;
  float middle_trunk_share = 0.357f;
  // Height of the neck joint, fraction of stature (the seed's table: at shoulder height).
  float neck_height = 0.818f;
  // How much longer thigh + shank are than the hip joints' height above the ankle joints,
  // fraction of stature (SolverParams::leg_slack_ratio). The rest pose keeps straight legs, so
  // its knees and ankles sit lower by half and all of it; the foot below the ankle is unchanged.
  float leg_slack = 0.f;
};

// True when every field is finite, the lengths and widths are positive (leg_slack, eye_forward and
// the trunk shares may be 0) and the heights stand in order: ankle < knee < hip < shoulder <= neck
// < chin < eye <= 1 (stature), with the trunk shares summing to less than 1.
bool valid(const HumanoidProportions& proportions);

// The default proportions for a sex. Drillis & Contini do not differ by sex; the trunk split does
// (de Leva 1996: UPT/MPT/LPT length ratios differ between males and females).
HumanoidProportions default_proportions(Sex sex);

// [embody] The same body with the joints where a skeleton's joint centres are: the head joint at
// the skull base (atlanto-occipital joint, about 2 cm below the tragion: 0.910 H), the neck joint
// at C7 (cervicale height 0.865 H, ANSUR II means), the upper arm joints at the glenohumeral
// centres, 0.215 H apart (biacromial breadth 0.259 H less the deltoid and joint offsets).
// SolverParams::joint_centre_proportions selects it.
HumanoidProportions joint_centre_proportions(Sex sex);

// Rest offsets (parent space, metres) of the canonical 22-joint humanoid scaled to `stature_m`.
// Never allocates: used by the solver at calibration.
void humanoid_rest_offsets(Sex sex, float stature_m, const HumanoidProportions& proportions,
                           std::span<glm::vec3, kJointCount> rest_offsets_ls);

// Start-up helper: the default humanoid as an editable RawSkeleton with VRM names.
RawSkeleton make_humanoid(const BodyProfile& profile);

}  // namespace embody::core
