#include "embody/core/trunk.h"

#include <array>
#include <cmath>

#include <glm/geometric.hpp>

#include <embody_test_matchers.h>

#include "core_test_util.h"

namespace embody::core {
namespace {

using test::standing_input;
constexpr float kDt = 1.f / 60.f;

struct Fixture {
  std::array<glm::vec3, kJointCount> rest{};
  TrunkBody body{rest};
  TrackingFilter filter;

  explicit Fixture(const SolverParams& params) {
    const float stature = test::kEyeHeightM / params.eye_height_ratio;
    const HumanoidProportions proportions = default_proportions(Sex::male);
    humanoid_rest_offsets(Sex::male, stature, proportions, rest);
    body.eye_offset_head_ls = {0.f, (params.eye_height_ratio - proportions.chin_height) * stature,
                               proportions.eye_forward * stature};
    body.standing_eye_height_m = test::kEyeHeightM;
    filter.reset(standing_input(), params.grip_to_wrist_m);
  }
  float trunk_m() const {
    return rest[index_of(Joint::spine)].y + rest[index_of(Joint::chest)].y +
           rest[index_of(Joint::upper_chest)].y + rest[index_of(Joint::neck)].y;
  }
};

// The user faces -Z; the avatar's pelvis then faces -Z too: a half turn about +Y from its +Z.
const glm::quat kFacingMinusZ{0.f, 0.f, 1.f, 0.f};

TEST(Trunk, StandingThePelvisHangsTheTrunksLengthStraightBelowTheNeck) {
  const SolverParams params = SolverParams::seed();
  Fixture fx(params);
  Trunk trunk;
  const TrackedFrame& frame = fx.filter.update(params, kDt, standing_input());
  const TrunkPose pose = trunk.place(params, fx.body, kDt, frame, kFacingMinusZ, true);
  EXPECT_NEAR(pose.trunk_m, fx.trunk_m(), 1e-6f);
  EXPECT_NEAR(pose.hips_target_ws.x, pose.neck_ws.x, 1e-6f);
  EXPECT_NEAR(pose.hips_target_ws.z, pose.neck_ws.z, 1e-6f);
  EXPECT_NEAR(pose.neck_ws.y - pose.hips_target_ws.y, fx.trunk_m(), 1e-5f);
}

TEST(Trunk, CrouchingMovesThePelvisTargetBehindTheNeckAndDown) {
  const SolverParams params = SolverParams::embody();
  Fixture fx(params);
  Trunk trunk;
  const TrackedFrame& frame =
      fx.filter.update(params, kDt, standing_input(0.f, 0.f, 0.f, test::kEyeHeightM - 0.4f));
  const TrunkPose pose = trunk.place(params, fx.body, kDt, frame, kFacingMinusZ, true);
  // Behind = +Z for a user facing -Z; the trunk keeps its length.
  EXPECT_GT(pose.hips_target_ws.z - pose.neck_ws.z, 0.05f);
  EXPECT_NEAR(glm::length(pose.neck_ws - pose.hips_target_ws), fx.trunk_m(), 1e-4f);
  // ... but never flatter than the crouch's lean share allows.
  EXPECT_LE(pose.hips_target_ws.z - pose.neck_ws.z,
            params.crouch_max_lean_share * fx.trunk_m() + 1e-5f);
}

TEST(Trunk, TheSpringReachesItsTargetWithoutOvershootAndNeverLagsPastTheLimit) {
  const SolverParams params = SolverParams::seed();
  Trunk trunk;
  trunk.reset({0.f, 1.f, 0.f});
  const glm::vec3 target{0.f, 1.f, -0.1f};
  trunk.follow(params, kDt, {0.f, 1.f, 0.f}, true);
  float previous = 0.f;
  for (int tick = 0; tick < 60; ++tick) {
    trunk.follow(params, kDt, target, false);
    const float z = trunk.hips_ws().z;
    EXPECT_LE(z, previous + 1e-7f);  // moves towards -0.1 monotonically
    EXPECT_GE(z, target.z - 1e-6f);  // never past it
    previous = z;
  }
  EXPECT_NEAR(trunk.hips_ws().z, target.z, 1e-3f);
  // A teleported target: the pelvis is pulled to within the lag limit at once.
  const glm::vec3 far{5.f, 1.f, 5.f};
  trunk.follow(params, kDt, far, false);
  EXPECT_LE(glm::length(trunk.hips_ws() - far), params.trunk_max_lag_m + 1e-5f);
}

TEST(Trunk, AHunchFromHandsHangingBehindTheEyesMovesThePelvisBack) {
  SolverParams params = SolverParams::embody();
  params.crouch_pelvis_share = 0.f;  // only the hunch leans
  Fixture fx(params);
  Trunk trunk;
  TrackingInput in = standing_input();
  in.left_controller.position_ws.z += 0.25f;  // hands 25 cm further behind the eyes (+Z)
  in.right_controller.position_ws.z += 0.25f;
  const TrackedFrame& frame = fx.filter.update(params, kDt, in);
  const TrunkPose pose = trunk.place(params, fx.body, kDt, frame, kFacingMinusZ, true);
  EXPECT_GT(trunk.hunch_m(), 0.1f);
  EXPECT_GT(pose.hips_target_ws.z - pose.neck_ws.z, 0.1f);
}

}  // namespace
}  // namespace embody::core
