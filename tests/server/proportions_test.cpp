// The calibrate's proportions as the solver takes them (server/sim/proportions.h).
#include "sim/proportions.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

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

using P = proto::Proportions;
constexpr std::array<float P::*, 16> kFields = {
    &P::eye_height,  &P::chin_height,      &P::neck_height,       &P::shoulder_height,
    &P::hip_height,  &P::knee_height,      &P::ankle_height,      &P::shoulder_width,
    &P::hip_width,   &P::upper_arm_length, &P::forearm_length,    &P::hand_length,
    &P::foot_length, &P::eye_forward,      &P::upper_trunk_share, &P::middle_trunk_share};

// proto's decoder and core's solver each check proportions (proto cannot include core); every
// set the decoder admits must be one the solver takes once rescaled, or a calibrate the server
// accepted would fail inside the tick. Fields are drawn from edge values and from each other, so
// most draws sit on a boundary of one rule or another.
TEST(SolverProportions, EverySetTheDecoderAdmitsTheSolverTakes) {
  const float picks[] = {0.f,   1e-6f, 0.04f,  0.05f, 0.11f,  0.15f, 0.25f,  0.28f, 0.4f,
                         0.52f, 0.6f,  0.815f, 0.82f, 0.865f, 0.93f, 0.999f, 1.f};
  std::uint64_t state = 0x9e3779b97f4a7c15u;
  int admitted = 0;
  for (int draw = 0; draw < 200000; ++draw) {
    proto::Proportions p = sample();
    for (int changes = 0; changes < 3; ++changes) {
      state = state * 6364136223846793005u + 1442695040888963407u;
      const auto field = static_cast<std::size_t>((state >> 33) % kFields.size());
      const auto pick = static_cast<std::size_t>((state >> 45) % (sizeof picks / sizeof picks[0]));
      p.*kFields[field] =
          (state >> 20) % 3 == 0 ? p.*kFields[(field + 1 + pick) % kFields.size()] : picks[pick];
    }
    if (!proto::valid(p)) {
      continue;
    }
    ++admitted;
    const core::HumanoidProportions q = to_solver_proportions(p, 0.936f);
    ASSERT_TRUE(core::valid(q)) << "draw " << draw;
    ASSERT_LT(q.chin_height, 0.936f) << "draw " << draw;  // BodySolver::calibrate's own rule
  }
  EXPECT_GT(admitted, 1000);  // the draws reach the admitted side often, not only the refused
}

}  // namespace
}  // namespace embody::server
