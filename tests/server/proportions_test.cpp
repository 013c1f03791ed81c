// The calibrate's proportions as the solver takes them (server/sim/proportions.h).
#include "sim/proportions.h"

#include <gtest/gtest.h>

namespace embody::server {
namespace {

proto::Proportions sample() {
  return {0.93f, 0.865f, 0.82f, 0.815f, 0.52f, 0.28f, 0.04f, 0.25f,
          0.2f,  0.19f,  0.15f, 0.11f,  0.15f, 0.05f, 0.4f,  0.35f};
}

TEST(SolverProportions, PutTheEyesAtTheSolversEyeHeightRatioAndScaleTheRest) {
  const proto::Proportions p = sample();
  ASSERT_TRUE(proto::valid(p));
  const core::HumanoidProportions q = to_solver_proportions(p, 0.936f);
  const float k = 0.936f / 0.93f;
  EXPECT_FLOAT_EQ(q.eye_height, 0.936f);
  EXPECT_FLOAT_EQ(q.chin_height, 0.865f * k);
  EXPECT_FLOAT_EQ(q.hip_height, 0.52f * k);
  EXPECT_FLOAT_EQ(q.upper_arm_length, 0.19f * k);
  EXPECT_FLOAT_EQ(q.foot_length, 0.15f * k);
  EXPECT_FLOAT_EQ(q.upper_trunk_share, 0.4f);  // a ratio of lengths: unchanged
  EXPECT_FLOAT_EQ(q.leg_slack, 0.f);
  EXPECT_TRUE(core::valid(q));
}

TEST(SolverProportions, AModelWithHighEyesStaysValidForTheSolver) {
  // Chin at 0.95 is above the solver's eye ratio; rescaled, it is below it again.
  proto::Proportions p = sample();
  p.eye_height = 0.99f;
  p.chin_height = 0.95f;
  ASSERT_TRUE(proto::valid(p));
  const core::HumanoidProportions q = to_solver_proportions(p, 0.936f);
  EXPECT_LT(q.chin_height, 0.936f);
  EXPECT_TRUE(core::valid(q));
}

}  // namespace
}  // namespace embody::server
