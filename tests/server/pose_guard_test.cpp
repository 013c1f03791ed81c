#include "sim/pose_guard.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "embody/proto/binary.h"

namespace embody::server {
namespace {

proto::PoseMessage standing(std::uint32_t seq, float x = 0.f) {
  proto::PoseMessage p;
  p.seq = seq;
  p.client_time_s = seq / 60.0;
  p.valid_mask = 0b111;
  p.devices[0].position_ws = {x, 1.65f, 0.f};
  p.devices[1].position_ws = {x - 0.25f, 1.0f, -0.15f};
  p.devices[2].position_ws = {x + 0.25f, 1.0f, -0.15f};
  return p;
}

std::array<std::uint8_t, proto::kPoseBinaryBytes> encode(const proto::PoseMessage& p) {
  std::array<std::uint8_t, proto::kPoseBinaryBytes> bytes{};
  EXPECT_TRUE(proto::encode_pose_binary(p, bytes).ok());
  return bytes;
}

TEST(PoseGuard, AcceptsAValidPoseAndGivesItBack) {
  PoseGuard guard;
  proto::PoseMessage out;
  const auto check = guard.check_binary(encode(standing(1)), 0.0, out);
  EXPECT_EQ(check.verdict, PoseVerdict::kAccepted);
  EXPECT_EQ(out.seq, 1u);
}

TEST(PoseGuard, RejectsNanWithTheDecodersReason) {
  PoseGuard guard;
  auto bytes = encode(standing(1));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&bytes[20], &nan, sizeof nan);  // hmd position y
  proto::PoseMessage out;
  const auto check = guard.check_binary(bytes, 0.0, out);
  EXPECT_EQ(check.verdict, PoseVerdict::kRejected);
  EXPECT_EQ(check.reason, "not_finite");
}

TEST(PoseGuard, RejectsAnImpossibleJumpButAcceptsItOnceEnoughTimePassed) {
  PoseGuard guard;
  EXPECT_EQ(guard.check_decoded(standing(1, 0.f), 0.0).verdict, PoseVerdict::kAccepted);
  const auto jump = guard.check_decoded(standing(2, 5.f), 0.016);
  EXPECT_EQ(jump.verdict, PoseVerdict::kRejected);
  EXPECT_EQ(jump.reason, "jump");
  // 5 m at 12 m/s takes ~0.4 s: a teleport is accepted after that.
  EXPECT_EQ(guard.check_decoded(standing(3, 5.f), 0.5).verdict, PoseVerdict::kAccepted);
}

TEST(PoseGuard, RejectsAnHmdBelowTheFloorRangeOfTheSolver) {
  PoseGuard guard;
  auto p = standing(1);
  p.devices[0].position_ws.y = -3.f;
  EXPECT_EQ(guard.check_decoded(p, 0.0).verdict, PoseVerdict::kRejected);
}

TEST(PoseGuard, PersistentInvalidInputAsksForAClose) {
  PoseGuardLimits limits;
  limits.max_consecutive_invalid = 10;
  PoseGuard guard(limits);
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(guard.reject_decode(proto::DecodeError::kNotFinite).verdict, PoseVerdict::kRejected);
  }
  EXPECT_EQ(guard.reject_decode(proto::DecodeError::kNotFinite).verdict,
            PoseVerdict::kCloseInvalid);
}

TEST(PoseGuard, AValidPoseResetsThePersistenceCount) {
  PoseGuardLimits limits;
  limits.max_consecutive_invalid = 3;
  PoseGuard guard(limits);
  guard.reject_decode(proto::DecodeError::kNotFinite);
  guard.reject_decode(proto::DecodeError::kNotFinite);
  EXPECT_EQ(guard.check_decoded(standing(1), 0.0).verdict, PoseVerdict::kAccepted);
  EXPECT_EQ(guard.reject_decode(proto::DecodeError::kNotFinite).verdict, PoseVerdict::kRejected);
}

TEST(PoseGuard, RateLimitAllowsTheBurstThenTheSustainedRate) {
  PoseGuardLimits limits;
  limits.rate_hz = 100;
  limits.burst = 10;
  PoseGuard guard(limits);
  int admitted = 0;
  for (int i = 0; i < 50; ++i)
    admitted += guard.admit_pose(0.0) == RateVerdict::kAdmitted ? 1 : 0;
  EXPECT_EQ(admitted, 10);
  // 0.1 s later: 10 more tokens.
  admitted = 0;
  for (int i = 0; i < 50; ++i)
    admitted += guard.admit_pose(0.1) == RateVerdict::kAdmitted ? 1 : 0;
  EXPECT_EQ(admitted, 10);
}

TEST(PoseGuard, AFloodFarAboveTheRateAsksForAClose) {
  PoseGuardLimits limits;
  limits.rate_hz = 100;
  limits.burst = 10;
  limits.rate_close_factor = 3;
  PoseGuard guard(limits);
  int dropped = 0;
  RateVerdict verdict = RateVerdict::kAdmitted;
  for (int i = 0; i < 400 && verdict != RateVerdict::kClose; ++i) {
    verdict = guard.admit_pose(0.5);
    dropped += verdict == RateVerdict::kDropped ? 1 : 0;
  }
  EXPECT_EQ(verdict, RateVerdict::kClose);
  EXPECT_EQ(dropped, 300) << "the close comes after 3 x rate_hz drops within one second";
}

}  // namespace
}  // namespace embody::server
