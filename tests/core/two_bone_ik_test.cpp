#include "embody/core/two_bone_ik.h"

#include <glm/geometric.hpp>

#include <embody_test_matchers.h>

namespace embody::core {
namespace {

const glm::vec3 kRoot{0.f, 1.f, 0.f};
const glm::vec3 kDown{0.f, -1.f, 0.f};

TEST(TwoBoneIk, ReachesAReachableTargetWithExactSegmentLengths) {
  const glm::vec3 target{0.1f, 0.4f, 0.2f};
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, target, 0.45f, 0.42f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_TRUE(r.reached);
  EXPECT_VEC3_NEAR(r.end_ws, target, 1e-6f);
  EXPECT_NEAR(glm::length(r.mid_ws - kRoot), 0.45f, 1e-5f);
  EXPECT_NEAR(glm::length(r.end_ws - r.mid_ws), 0.42f, 1e-5f);
}

TEST(TwoBoneIk, BendsTowardsThePole) {
  const glm::vec3 target{0.f, 0.3f, 0.f};
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, target, 0.45f, 0.42f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_GT(r.mid_ws.z, 0.1f);
  EXPECT_NEAR(r.mid_ws.x, 0.f, 1e-6f);
}

TEST(TwoBoneIk, ReportsATargetBeyondReachAndPointsAtIt) {
  const glm::vec3 target{0.f, -1.f, 0.f};  // 2 m away, chain is 0.87 m
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, target, 0.45f, 0.42f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_FALSE(r.reached);
  EXPECT_NEAR(glm::length(r.end_ws - kRoot), 0.87f, 1e-4f);
  EXPECT_VEC3_NEAR(glm::normalize(r.end_ws - kRoot), kDown, 1e-5f);
}

TEST(TwoBoneIk, ReportsATargetTooCloseForUnequalBones) {
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, kRoot + glm::vec3(0.f, -0.01f, 0.f), 0.45f,
                                              0.30f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_FALSE(r.reached);
  EXPECT_NEAR(glm::length(r.end_ws - kRoot), 0.15f, 1e-4f);
}

TEST(TwoBoneIk, TargetOnTheRootUsesTheFallbackAxisAndStaysFinite) {
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, kRoot, 0.45f, 0.42f, {0.f, 0.f, 1.f}, kDown);
  EXPECT_FALSE(r.reached);  // closer than |upper - lower|
  EXPECT_TRUE(std::isfinite(r.mid_ws.x) && std::isfinite(r.mid_ws.y) && std::isfinite(r.mid_ws.z));
}

TEST(TwoBoneIk, PoleParallelToTheChainStillGivesAFiniteBend) {
  const TwoBoneIkResult r = solve_two_bone_ik(kRoot, {0.f, 0.4f, 0.f}, 0.45f, 0.42f, kDown, kDown);
  EXPECT_TRUE(r.reached);
  EXPECT_NEAR(glm::length(r.mid_ws - kRoot), 0.45f, 1e-5f);
  EXPECT_VEC3_NEAR(r.end_ws, glm::vec3(0.f, 0.4f, 0.f), 1e-6f);
}

}  // namespace
}  // namespace embody::core
