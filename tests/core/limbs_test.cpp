#include "embody/core/limbs.h"

#include <array>
#include <cmath>

#include <glm/geometric.hpp>

#include <embody_test_matchers.h>

#include "core_test_util.h"

namespace embody::core {
namespace {

using test::standing_input;
constexpr float kDt = 1.f / 60.f;
// The user faces -Z; the avatar's pelvis then faces -Z too: a half turn about +Y from its +Z.
const glm::quat kFacingMinusZ{0.f, 0.f, 1.f, 0.f};
const glm::vec3 kForward{0.f, 0.f, -1.f};

glm::vec3 at(const std::array<JointTransform, kJointCount>& world, Joint joint) {
  return world[index_of(joint)].position;
}

// A standing avatar of the default humanoid: the trunk stage's pose and the feet under the hip
// joints, ready for Limbs::pose.
struct Fixture {
  SolverParams params = SolverParams::seed();
  std::array<glm::vec3, kJointCount> rest{};
  LimbsBody body{rest};
  TrunkBody trunk_body{rest};
  TrackingFilter filter;
  Trunk trunk;
  LimbTargets targets;
  std::array<JointTransform, kJointCount> world{};

  Fixture() {
    const float stature = test::kEyeHeightM / params.eye_height_ratio;
    const HumanoidProportions proportions = default_proportions(Sex::male);
    humanoid_rest_offsets(Sex::male, stature, proportions, rest);
    trunk_body.eye_offset_head_ls = {0.f,
                                     (params.eye_height_ratio - proportions.chin_height) * stature,
                                     proportions.eye_forward * stature};
    trunk_body.standing_eye_height_m = test::kEyeHeightM;
    body.stature_m = stature;
    body.upper_arm_m = glm::length(rest[index_of(Joint::left_lower_arm)]);
    body.forearm_m = glm::length(rest[index_of(Joint::left_hand)]);
    body.thigh_m = glm::length(rest[index_of(Joint::left_lower_leg)]);
    body.shank_m = glm::length(rest[index_of(Joint::left_foot)]);
    body.ankle_above_sole_m = {-rest[index_of(Joint::left_toes)].y / 0.7f,
                               -rest[index_of(Joint::right_toes)].y / 0.7f};
    filter.reset(standing_input(), params.grip_to_wrist_m);
  }

  // Poses the avatar for `input`; the pelvis sits on its target, lowered by `crouch_m`.
  std::uint8_t pose(const TrackingInput& input, float crouch_m = 0.f) {
    const TrackedFrame& frame = filter.update(params, kDt, input);
    const TrunkPose trunk_pose = trunk.place(params, trunk_body, kDt, frame, kFacingMinusZ, true);
    trunk.follow(params, kDt, trunk_pose.hips_target_ws, true);
    targets.hips_ws = trunk.hips_ws() - glm::vec3(0.f, crouch_m, 0.f);
    targets.hips_heading_ws = kForward;
    for (int side = 0; side < 2; ++side) {
      const int upper_leg =
          side == 0 ? index_of(Joint::left_upper_leg) : index_of(Joint::right_upper_leg);
      glm::vec3 sole = trunk.hips_ws() + kFacingMinusZ * rest[upper_leg];
      sole.y = 0.f;
      if (!moved_feet) {
        targets.sole_ws[side] = sole;
      }
      targets.foot_heading_ws[side] = kForward;
    }
    return limbs.pose(params, body, kDt, frame, trunk_pose, targets, true, world);
  }

  Limbs limbs;
  bool moved_feet = false;
};

TEST(Limbs, TrackedWristsAreReachedWithBonesOfTheirRestLength) {
  Fixture fx;
  const TrackingInput in = standing_input();
  const std::uint8_t unreachable = fx.pose(in);
  EXPECT_EQ(unreachable & (kIkLeftArm | kIkRightArm), 0);
  const TrackedFrame& frame = fx.filter.frame();
  EXPECT_VEC3_NEAR(at(fx.world, Joint::left_hand), frame.wrist_ws[0], 1e-4f);
  EXPECT_VEC3_NEAR(at(fx.world, Joint::right_hand), frame.wrist_ws[1], 1e-4f);
  EXPECT_NEAR(
      glm::length(at(fx.world, Joint::left_lower_arm) - at(fx.world, Joint::left_upper_arm)),
      fx.body.upper_arm_m, 1e-4f);
  EXPECT_NEAR(glm::length(at(fx.world, Joint::left_hand) - at(fx.world, Joint::left_lower_arm)),
              fx.body.forearm_m, 1e-4f);
  // The hand turns with the controller.
  EXPECT_TRUE(test::finite(fx.world[index_of(Joint::left_hand)].rotation));
}

TEST(Limbs, AWristOutOfReachSetsItsBitAndTheArmPointsStraightAtIt) {
  Fixture fx;
  TrackingInput in = standing_input();
  in.left_controller.position_ws += glm::vec3(-2.f, 0.5f, 0.f);  // 2 m out to the left
  const std::uint8_t unreachable = fx.pose(in);
  EXPECT_NE(unreachable & kIkLeftArm, 0);
  EXPECT_EQ(unreachable & kIkRightArm, 0);
  const glm::vec3 shoulder = at(fx.world, Joint::left_upper_arm);
  const glm::vec3 to_target = glm::normalize(fx.filter.frame().wrist_ws[0] - shoulder);
  const glm::vec3 to_hand = at(fx.world, Joint::left_hand) - shoulder;
  EXPECT_NEAR(glm::length(to_hand), fx.body.upper_arm_m + fx.body.forearm_m, 1e-4f);
  EXPECT_GT(glm::dot(glm::normalize(to_hand), to_target), 0.9999f);
}

TEST(Limbs, AnUntrackedArmHangsRelaxedAtTheSide) {
  Fixture fx;
  TrackingInput in = standing_input();
  in.valid_mask = kHmdValid | kRightValid;
  fx.pose(in);
  const glm::vec3 shoulder = at(fx.world, Joint::left_upper_arm);
  const glm::vec3 hand = at(fx.world, Joint::left_hand);
  const float arm = fx.body.upper_arm_m + fx.body.forearm_m;
  EXPECT_NEAR(shoulder.y - hand.y, 0.97f * arm, 0.02f);  // hanging, not quite straight
  EXPECT_LT(hand.z, shoulder.z);                         // a little forward (-Z) of the shoulder
  EXPECT_NEAR(hand.x, shoulder.x, 0.02f);                // beside the body, not across it
}

TEST(Limbs, TheAnklesSitAboveTheFeetAndCrouchingBendsTheKneesForward) {
  Fixture fx;
  const std::uint8_t unreachable = fx.pose(standing_input(), 0.15f);
  EXPECT_EQ(unreachable & (kIkLeftLeg | kIkRightLeg), 0);
  for (int side = 0; side < 2; ++side) {
    const Joint foot = side == 0 ? Joint::left_foot : Joint::right_foot;
    const Joint knee = side == 0 ? Joint::left_lower_leg : Joint::right_lower_leg;
    const Joint hip = side == 0 ? Joint::left_upper_leg : Joint::right_upper_leg;
    EXPECT_VEC3_NEAR(
        at(fx.world, foot),
        fx.targets.sole_ws[side] + glm::vec3(0.f, fx.body.ankle_above_sole_m[side], 0.f), 1e-4f);
    // The knee ahead (-Z) of the hip-ankle line by more than a centimetre.
    const float line_z = 0.5f * (at(fx.world, hip).z + at(fx.world, foot).z);
    EXPECT_LT(at(fx.world, knee).z, line_z - 0.01f) << "side " << side;
  }
}

TEST(Limbs, AFootBeyondTheLegsReachSetsItsBit) {
  Fixture fx;
  fx.pose(standing_input());  // the feet under the hip joints first
  fx.moved_feet = true;
  fx.targets.sole_ws[1] += glm::vec3(0.f, 0.f, 1.f);  // the right foot a metre behind
  const std::uint8_t unreachable = fx.pose(standing_input());
  EXPECT_NE(unreachable & kIkRightLeg, 0);
  EXPECT_EQ(unreachable & kIkLeftLeg, 0);
}

TEST(Limbs, ACapturedKneeBendsTheLegTowardsIt) {
  Fixture fx;
  // [match] knees captured behind the legs (+Z): the legs bend backwards, as a sitting capture's
  // would be retargeted.
  std::array<glm::vec3, 2> knees{};
  fx.pose(standing_input(), 0.15f);
  for (int side = 0; side < 2; ++side) {
    const Joint knee = side == 0 ? Joint::left_lower_leg : Joint::right_lower_leg;
    knees[side] = at(fx.world, knee) + glm::vec3(0.f, 0.f, 0.5f);
  }
  fx.targets.knee_ws = &knees;
  fx.pose(standing_input(), 0.15f);
  for (int side = 0; side < 2; ++side) {
    const Joint foot = side == 0 ? Joint::left_foot : Joint::right_foot;
    const Joint knee = side == 0 ? Joint::left_lower_leg : Joint::right_lower_leg;
    const Joint hip = side == 0 ? Joint::left_upper_leg : Joint::right_upper_leg;
    const float line_z = 0.5f * (at(fx.world, hip).z + at(fx.world, foot).z);
    EXPECT_GT(at(fx.world, knee).z, line_z + 0.01f) << "side " << side;
  }
}

}  // namespace
}  // namespace embody::core
