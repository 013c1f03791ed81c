#include "embody/core/skeleton.h"

#include <cmath>
#include <limits>

#include <embody_test_matchers.h>

namespace embody::core {
namespace {

TEST(Skeleton, JointNamesAreVrmNamesInWireOrder) {
  EXPECT_EQ(joint_name(Joint::hips), "hips");
  EXPECT_EQ(joint_name(Joint::upper_chest), "upperChest");
  EXPECT_EQ(joint_name(Joint::right_toes), "rightToes");
  EXPECT_EQ(index_of(Joint::left_upper_leg), 14);
  EXPECT_EQ(parent_of(Joint::left_shoulder), Joint::upper_chest);
  EXPECT_EQ(parent_of(Joint::right_upper_leg), Joint::hips);
}

TEST(Skeleton, DefaultHumanoidBuildsIntoACanonicalSkeleton) {
  Skeleton skeleton;
  ASSERT_EQ(build_skeleton(make_humanoid(BodyProfile::average_male()), skeleton),
            SkeletonError::ok);
  EXPECT_EQ(skeleton.joint_count(), kJointCount);
  EXPECT_TRUE(skeleton.is_canonical_humanoid());
  EXPECT_EQ(skeleton.find("leftLowerArm"), index_of(Joint::left_lower_arm));
  EXPECT_EQ(skeleton.find("tail"), -1);
  EXPECT_EQ(skeleton.name(5), "head");
}

TEST(Skeleton, DefaultHumanoidFollowsTheAnthropometricTable) {
  const float h = 1.8f;
  glm::vec3 offsets[kJointCount];
  humanoid_rest_offsets(Sex::male, h, default_proportions(Sex::male), offsets);
  EXPECT_NEAR(offsets[0].y, 0.530f * h, 1e-5f);                                // hip height
  EXPECT_NEAR(offsets[index_of(Joint::left_lower_arm)].x, 0.186f * h, 1e-5f);  // upper arm
  EXPECT_NEAR(offsets[index_of(Joint::left_hand)].x, 0.146f * h, 1e-5f);       // forearm
  EXPECT_NEAR(-offsets[index_of(Joint::left_lower_leg)].y, (0.530f - 0.285f) * h, 1e-5f);
  EXPECT_NEAR(-offsets[index_of(Joint::left_foot)].y, (0.285f - 0.039f) * h, 1e-5f);
  // Mirror symmetry of the two sides.
  EXPECT_FLOAT_EQ(offsets[index_of(Joint::left_upper_arm)].x,
                  -offsets[index_of(Joint::right_upper_arm)].x);
  // Hips to neck adds up to shoulder height.
  const float neck_y = offsets[0].y + offsets[1].y + offsets[2].y + offsets[3].y + offsets[4].y;
  EXPECT_NEAR(neck_y, 0.818f * h, 1e-5f);
}

TEST(Skeleton, RejectsAParentThatComesAfterItsChild) {
  RawSkeleton raw;
  raw.joints = {{"root", -1, {}}, {"a", 2, {}}, {"b", 0, {}}};
  Skeleton skeleton;
  EXPECT_EQ(build_skeleton(raw, skeleton), SkeletonError::bad_parent);
  EXPECT_EQ(skeleton.joint_count(), 0);
}

TEST(Skeleton, RejectsTwoRoots) {
  RawSkeleton raw;
  raw.joints = {{"a", -1, {}}, {"b", -1, {}}};
  Skeleton skeleton;
  EXPECT_EQ(build_skeleton(raw, skeleton), SkeletonError::not_single_root);
}

TEST(Skeleton, RejectsDuplicateNamesEmptyAndNonFiniteOffsets) {
  Skeleton skeleton;
  RawSkeleton raw;
  EXPECT_EQ(build_skeleton(raw, skeleton), SkeletonError::empty);
  raw.joints = {{"a", -1, {}}, {"a", 0, {}}};
  EXPECT_EQ(build_skeleton(raw, skeleton), SkeletonError::duplicate_name);
  raw.joints = {{"a", -1, {}}, {"b", 0, {std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f}}};
  EXPECT_EQ(build_skeleton(raw, skeleton), SkeletonError::non_finite_offset);
}

}  // namespace
}  // namespace embody::core
