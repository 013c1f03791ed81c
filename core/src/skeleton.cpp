#include "embody/core/skeleton.h"

#include <cassert>
#include <cmath>
#include <cstring>
#include <new>

namespace embody::core {
namespace {

constexpr std::string_view kJointNames[kJointCount] = {
    "hips",          "spine",         "chest",         "upperChest",    "neck",
    "head",          "leftShoulder",  "leftUpperArm",  "leftLowerArm",  "leftHand",
    "rightShoulder", "rightUpperArm", "rightLowerArm", "rightHand",     "leftUpperLeg",
    "leftLowerLeg",  "leftFoot",      "leftToes",      "rightUpperLeg", "rightLowerLeg",
    "rightFoot",     "rightToes",
};

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

std::string_view joint_name(Joint joint) {
  const int i = index_of(joint);
  assert(i >= 0 && i < kJointCount);
  return kJointNames[i];
}

Joint parent_of(Joint joint) {
  assert(joint != Joint::hips);
  return static_cast<Joint>(kHumanoidParents[index_of(joint)]);
}

std::string_view to_string(SkeletonError error) {
  switch (error) {
    case SkeletonError::ok:
      return "ok";
    case SkeletonError::empty:
      return "empty";
    case SkeletonError::too_many_joints:
      return "too_many_joints";
    case SkeletonError::bad_parent:
      return "bad_parent";
    case SkeletonError::not_single_root:
      return "not_single_root";
    case SkeletonError::duplicate_name:
      return "duplicate_name";
    case SkeletonError::non_finite_offset:
      return "non_finite_offset";
  }
  return "unknown";
}

std::string_view Skeleton::name(int joint_index) const {
  assert(joint_index >= 0 && joint_index < joint_count_);
  const std::uint32_t begin = name_offsets_[joint_index];
  const std::uint32_t end = name_offsets_[joint_index + 1];
  return {names_ + begin, end - begin};
}

int Skeleton::find(std::string_view joint_name_to_find) const {
  for (int i = 0; i < joint_count_; ++i) {
    if (name(i) == joint_name_to_find) {
      return i;
    }
  }
  return -1;
}

bool Skeleton::is_canonical_humanoid() const {
  if (joint_count_ != kJointCount) {
    return false;
  }
  for (int i = 0; i < kJointCount; ++i) {
    if (parents_[i] != kHumanoidParents[i] || name(i) != kJointNames[i]) {
      return false;
    }
  }
  return true;
}

SkeletonError build_skeleton(const RawSkeleton& raw, Skeleton& out) {
  const std::size_t n = raw.joints.size();
  if (n == 0) {
    return SkeletonError::empty;
  }
  if (n > std::size_t(kMaxSkeletonJoints)) {
    return SkeletonError::too_many_joints;
  }
  int roots = 0;
  std::size_t name_bytes = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const RawJoint& joint = raw.joints[i];
    if (joint.parent == -1) {
      ++roots;
    } else if (joint.parent < -1 || joint.parent >= int(i)) {
      return SkeletonError::bad_parent;
    }
    if (!finite(joint.rest_offset_ls)) {
      return SkeletonError::non_finite_offset;
    }
    if (joint.name.empty()) {
      return SkeletonError::duplicate_name;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (raw.joints[j].name == joint.name) {
        return SkeletonError::duplicate_name;
      }
    }
    name_bytes += joint.name.size();
  }
  if (roots != 1) {
    return SkeletonError::not_single_root;
  }

  // One allocation: offsets (align 4), name offsets (align 4), parents (align 2), names.
  const std::size_t offsets_bytes = n * sizeof(glm::vec3);
  const std::size_t name_offsets_bytes = (n + 1) * sizeof(std::uint32_t);
  const std::size_t parents_bytes = n * sizeof(std::int16_t);
  static_assert(alignof(glm::vec3) <= alignof(std::max_align_t));
  auto storage = std::make_unique<std::byte[]>(offsets_bytes + name_offsets_bytes + parents_bytes +
                                               name_bytes);
  std::byte* cursor = storage.get();
  auto* offsets = reinterpret_cast<glm::vec3*>(cursor);
  cursor += offsets_bytes;
  auto* name_offsets = reinterpret_cast<std::uint32_t*>(cursor);
  cursor += name_offsets_bytes;
  auto* parents = reinterpret_cast<std::int16_t*>(cursor);
  cursor += parents_bytes;
  auto* names = reinterpret_cast<char*>(cursor);

  std::uint32_t name_cursor = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const RawJoint& joint = raw.joints[i];
    new (offsets + i) glm::vec3(joint.rest_offset_ls);
    new (parents + i) std::int16_t(static_cast<std::int16_t>(joint.parent));
    new (name_offsets + i) std::uint32_t(name_cursor);
    std::memcpy(names + name_cursor, joint.name.data(), joint.name.size());
    name_cursor += static_cast<std::uint32_t>(joint.name.size());
  }
  new (name_offsets + n) std::uint32_t(name_cursor);

  out.storage_ = std::move(storage);
  out.joint_count_ = int(n);
  out.rest_offsets_ls_ = offsets;
  out.name_offsets_ = name_offsets;
  out.parents_ = parents;
  out.names_ = names;
  return SkeletonError::ok;
}

bool valid(const HumanoidProportions& p) {
  const float fields[] = {p.eye_height,     p.chin_height,       p.shoulder_height,
                          p.hip_height,     p.knee_height,       p.ankle_height,
                          p.shoulder_width, p.hip_width,         p.upper_arm_length,
                          p.forearm_length, p.hand_length,       p.foot_length,
                          p.eye_forward,    p.upper_trunk_share, p.middle_trunk_share,
                          p.neck_height,    p.leg_slack};
  for (const float f : fields) {
    if (!std::isfinite(f) || f < 0.f) {
      return false;
    }
  }
  const bool positive = p.ankle_height > 0.f && p.shoulder_width > 0.f && p.hip_width > 0.f &&
                        p.upper_arm_length > 0.f && p.forearm_length > 0.f && p.hand_length > 0.f &&
                        p.foot_length > 0.f;
  const bool ordered = p.ankle_height < p.knee_height && p.knee_height < p.hip_height &&
                       p.hip_height < p.shoulder_height && p.shoulder_height <= p.neck_height &&
                       p.neck_height < p.chin_height && p.chin_height < p.eye_height &&
                       p.eye_height <= 1.f;
  return positive && ordered && p.upper_trunk_share + p.middle_trunk_share < 1.f;
}

HumanoidProportions default_proportions(Sex sex) {
  HumanoidProportions p;
  if (sex == Sex::female) {
    p.upper_trunk_share = 0.371f;   // 228.0 / 614.8
    p.middle_trunk_share = 0.334f;  // 205.3 / 614.8
  }
  return p;
}

HumanoidProportions joint_centre_proportions(Sex sex) {
  HumanoidProportions p = default_proportions(sex);
  p.chin_height = 0.910f;  // the head joint: skull base
  p.neck_height = 0.865f;  // C7
  p.shoulder_width = 0.215f;
  p.hip_height = 0.550f;    // hip joint centres of optical-capture skeletons
  p.knee_height = 0.290f;   // knee joint centre
  p.ankle_height = 0.030f;  // ankle joint centre (talocrural axis)
  return p;
}

void humanoid_rest_offsets(Sex sex, float stature_m, const HumanoidProportions& p,
                           std::span<glm::vec3, kJointCount> out) {
  (void)sex;  // the sex enters through `p` (default_proportions)
  const float h = stature_m;
  // Model-space rest positions (T-pose, facing +Z, left = +X), then offsets child - parent.
  glm::vec3 pos[kJointCount];
  const float trunk = (p.neck_height - p.hip_height) * h;
  const float upper_trunk = p.upper_trunk_share * trunk;
  const float middle_trunk = p.middle_trunk_share * trunk;
  const float lower_trunk = trunk - upper_trunk - middle_trunk;
  pos[index_of(Joint::hips)] = {0.f, p.hip_height * h, 0.f};
  pos[index_of(Joint::spine)] =
      pos[index_of(Joint::hips)] + glm::vec3(0.f, lower_trunk, 0.f);  // navel
  pos[index_of(Joint::chest)] =
      pos[index_of(Joint::spine)] + glm::vec3(0.f, middle_trunk, 0.f);  // xiphoid
  pos[index_of(Joint::upper_chest)] =
      pos[index_of(Joint::chest)] + glm::vec3(0.f, 0.5f * upper_trunk, 0.f);
  pos[index_of(Joint::neck)] =
      pos[index_of(Joint::upper_chest)] + glm::vec3(0.f, 0.5f * upper_trunk, 0.f);
  pos[index_of(Joint::head)] = {0.f, p.chin_height * h, 0.f};
  const float half_shoulders = 0.5f * p.shoulder_width * h;
  const float clavicle_y = pos[index_of(Joint::neck)].y - 0.02f * h;
  const float half_hips = 0.25f * p.hip_width * h;  // hip joint centres ~ half the pelvis width
  for (int side = 0; side < 2; ++side) {
    const float s = side == 0 ? 1.f : -1.f;  // left = +X
    const int shoulder =
        side == 0 ? index_of(Joint::left_shoulder) : index_of(Joint::right_shoulder);
    pos[shoulder] = {s * 0.2f * half_shoulders, clavicle_y, 0.f};
    pos[shoulder + 1] = {s * half_shoulders, p.shoulder_height * h, 0.f};
    pos[shoulder + 2] = pos[shoulder + 1] + glm::vec3(s * p.upper_arm_length * h, 0.f, 0.f);
    pos[shoulder + 3] = pos[shoulder + 2] + glm::vec3(s * p.forearm_length * h, 0.f, 0.f);
    const int upper_leg =
        side == 0 ? index_of(Joint::left_upper_leg) : index_of(Joint::right_upper_leg);
    pos[upper_leg] = {s * half_hips, p.hip_height * h, 0.f};
    const float slack = p.leg_slack * h;
    const float ankle_y = p.ankle_height * h - slack;
    pos[upper_leg + 1] = {s * half_hips, p.knee_height * h - 0.5f * slack, 0.f};
    pos[upper_leg + 2] = {s * half_hips, ankle_y, 0.f};
    pos[upper_leg + 3] = {s * half_hips, 0.3f * p.ankle_height * h - slack,
                          0.55f * p.foot_length * h};
  }
  out[0] = pos[0];
  for (int i = 1; i < kJointCount; ++i) {
    out[i] = pos[i] - pos[kHumanoidParents[i]];
  }
}

RawSkeleton make_humanoid(const BodyProfile& profile) {
  glm::vec3 offsets[kJointCount];
  humanoid_rest_offsets(profile.sex, profile.height_m, default_proportions(profile.sex), offsets);
  RawSkeleton raw;
  raw.joints.resize(kJointCount);
  for (int i = 0; i < kJointCount; ++i) {
    raw.joints[i].name = std::string(kJointNames[i]);
    raw.joints[i].parent = kHumanoidParents[i];
    raw.joints[i].rest_offset_ls = offsets[i];
  }
  return raw;
}

}  // namespace embody::core
