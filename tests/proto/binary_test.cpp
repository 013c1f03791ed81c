// Behaviour of the binary pose and frame codecs (proto/include/embody/proto/binary.h).
#include "embody/proto/binary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace {

using namespace embody::proto;
using Bytes = std::vector<std::uint8_t>;

double angle_between_deg(const Quat& a, const Quat& b) {
  const double dot =
      std::fabs(double{a.x} * b.x + double{a.y} * b.y + double{a.z} * b.z + double{a.w} * b.w);
  return 2.0 * std::acos(std::fmin(1.0, dot)) * 180.0 / 3.14159265358979323846;
}

Quat random_unit_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  double c[4] = {n(rng), n(rng), n(rng), n(rng)};
  const double len = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
  return {static_cast<float>(c[0] / len), static_cast<float>(c[1] / len),
          static_cast<float>(c[2] / len), static_cast<float>(c[3] / len)};
}

AvatarState typical_avatar(std::uint16_t id) {
  AvatarState a;
  a.avatar_id = id;
  a.last_seq = 99;
  a.root_position_ws = {1.25f, 0.95f, -2.5f};
  std::mt19937_64 rng(id);
  for (auto& q : a.rotations_ls)
    q = random_unit_quat(rng);
  a.feet = {FootState::kStepping, FootState::kPlanted};
  return a;
}

PoseMessage typical_pose() {
  PoseMessage p;
  p.seq = 17;
  p.client_time_s = 3.25;
  p.valid_mask = 0x07;
  p.devices[0] = {{0.f, 1.7f, 0.f}, {0.f, 0.f, 0.f, 1.f}};
  p.devices[1] = {{-0.3f, 1.2f, -0.2f}, {0.f, 0.70710677f, 0.f, 0.70710677f}};
  p.devices[2] = {{0.3f, 1.2f, -0.2f}, {0.5f, 0.5f, 0.5f, 0.5f}};
  return p;
}

TEST(BinaryPose, RoundTripsBitExactly) {
  const PoseMessage p = typical_pose();
  Bytes b(measure_pose_binary());
  const EncodeResult r = encode_pose_binary(p, b);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.size, 100u);
  PoseMessage back;
  ASSERT_EQ(decode_pose_binary(b, back), DecodeError::kNone);
  EXPECT_EQ(back, p);
}

TEST(BinaryPose, EncodeRefusesInvalidValuesAndSmallBuffers) {
  PoseMessage p = typical_pose();
  Bytes b(measure_pose_binary());
  p.devices[1].orientation_ws.w = 0.5f;
  EXPECT_EQ(encode_pose_binary(p, b).error, EncodeError::kInvalidValue);
  p = typical_pose();
  p.client_time_s = NAN;
  EXPECT_EQ(encode_pose_binary(p, b).error, EncodeError::kInvalidValue);
  Bytes small(99);
  EXPECT_EQ(encode_pose_binary(typical_pose(), small).error, EncodeError::kBufferTooSmall);
}

TEST(BinaryPose, QuaternionJustInsideToleranceIsAccepted) {
  PoseMessage p = typical_pose();
  p.devices[0].orientation_ws = {0.f, 0.f, 0.f, 1.0009f};
  Bytes b(measure_pose_binary());
  ASSERT_TRUE(encode_pose_binary(p, b).ok());
  PoseMessage back;
  EXPECT_EQ(decode_pose_binary(b, back), DecodeError::kNone);
  p.devices[0].orientation_ws.w = 1.0011f;
  EXPECT_EQ(encode_pose_binary(p, b).error, EncodeError::kInvalidValue);
}

TEST(BinaryPose, PeekDispatchesOnTheTypeByte) {
  Bytes b(measure_pose_binary());
  ASSERT_TRUE(encode_pose_binary(typical_pose(), b).ok());
  BinaryType t{};
  EXPECT_EQ(peek_binary_type(b, t), DecodeError::kNone);
  EXPECT_EQ(t, BinaryType::kPose);
  EXPECT_EQ(peek_binary_type(std::span<const std::uint8_t>(b.data(), 1), t),
            DecodeError::kTruncated);
}

TEST(BinaryFrame, MeasureIsExactForEveryLayout) {
  for (int variant = 0; variant < 4; ++variant) {
    AvatarState a = typical_avatar(5);
    if (variant & 1)
      a.step_progress = std::array<float, 2>{0.25f, 1.f};
    if (variant & 2)
      a.debug = BalanceDebug{{0.f, 1.f, 0.f}, {0.f, 0.f, 0.f}};
    const std::vector<AvatarState> avatars(3, a);
    Bytes b(measure_frame(avatars));
    const EncodeResult r = encode_frame({1, 0.5}, avatars, b);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.size, b.size());
    EXPECT_EQ(measure_avatar(a),
              kAvatarBaseBytes + ((variant & 1) ? 2u : 0u) + ((variant & 2) ? 12u : 0u));
  }
}

TEST(BinaryFrame, BytesPerAvatarFor22JointsIsAtMost100) {
  AvatarState a = typical_avatar(1);
  a.step_progress = std::array<float, 2>{0.f, 0.5f};
  const std::size_t base = measure_avatar(typical_avatar(1));
  const std::size_t with_progress = measure_avatar(a);
  std::printf("[ bytes/avatar ] 22 joints: %zu base, %zu with step progress, %zu with debug\n",
              base, with_progress, with_progress + kAvatarDebugBytes);
  std::printf("[ bytes/frame  ] header %zu; 10 avatars %zu; 64 avatars %zu\n", kFrameHeaderBytes,
              measure_frame(std::vector<AvatarState>(10, a)),
              measure_frame(std::vector<AvatarState>(64, a)));
  EXPECT_EQ(base, 93u);
  EXPECT_LE(with_progress, 100u);
}

TEST(BinaryFrame, RoundTripKeepsIdsFeetAndPositionsWithinAMillimetre) {
  std::vector<AvatarState> avatars = {typical_avatar(1), typical_avatar(2)};
  avatars[1].step_progress = std::array<float, 2>{0.3f, 0.f};
  avatars[1].debug = BalanceDebug{{0.1234f, 0.987f, -0.5555f}, {0.1f, 0.f, -0.5f}};
  Bytes b(measure_frame(avatars));
  ASSERT_TRUE(encode_frame({77, 12.5}, avatars, b).ok());
  Frame f;
  ASSERT_EQ(decode_frame(b, f), DecodeError::kNone);
  EXPECT_EQ(f.header.tick, 77u);
  EXPECT_EQ(f.header.server_time_s, 12.5);
  ASSERT_EQ(f.avatars.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(f.avatars[i].avatar_id, avatars[i].avatar_id);
    EXPECT_EQ(f.avatars[i].last_seq, avatars[i].last_seq);
    EXPECT_EQ(f.avatars[i].feet, avatars[i].feet);
    EXPECT_NEAR(f.avatars[i].root_position_ws.x, avatars[i].root_position_ws.x, 0.0005);
    EXPECT_NEAR(f.avatars[i].root_position_ws.z, avatars[i].root_position_ws.z, 0.0005);
    for (std::size_t j = 0; j < kJointCount; ++j) {
      EXPECT_LT(angle_between_deg(f.avatars[i].rotations_ls[j], avatars[i].rotations_ls[j]), 0.56);
    }
  }
  EXPECT_FALSE(f.avatars[0].step_progress.has_value());
  ASSERT_TRUE(f.avatars[1].step_progress.has_value());
  EXPECT_NEAR((*f.avatars[1].step_progress)[0], 0.3, 0.5 / 255 + 1e-6);
  ASSERT_TRUE(f.avatars[1].debug.has_value());
  EXPECT_NEAR(f.avatars[1].debug->com_ws.x, 0.1234, 0.0005);
}

// The documented bound of the smallest-three quantisation (docs/protocol.md). Each kept component
// is off by at most h = (1/sqrt2)/255/2; the rebuilt largest one then moves by (sum c_i e_i)/w, so
// to first order the rotation is off by 2*|e| <= 2*sqrt(12)*h = 0.551 degrees, reached near
// (1/2, 1/2, 1/2, 1/2). Random rotations, plus rotations on the worst spots of the grid (halfway
// between two codes on all three components, around the 1/2 corner).
TEST(RotationQuantisation, WorstCaseErrorIsBelowTheDocumentedBound) {
  std::mt19937_64 rng(20261212);
  double worst = 0.0, sum = 0.0;
  const int kRandom = 500000;
  for (int i = 0; i < kRandom; ++i) {
    const Quat q = random_unit_quat(rng);
    Quat back;
    ASSERT_EQ(dequantize_rotation(quantize_rotation(q), back), DecodeError::kNone);
    const double e = angle_between_deg(q, back);
    worst = std::fmax(worst, e);
    sum += e;
  }
  const double step = 0.70710678118654752440 / 255.0;
  std::uniform_int_distribution<int> code(-250, 250);
  std::uniform_int_distribution<int> corner(175, 185);  // 0.5 is code 180.3 from the centre
  for (int i = 0; i < 400000; ++i) {
    double c[3];
    for (double& v : c)
      v = ((i % 2 ? code(rng) : corner(rng)) + 0.4999) * step;
    const double s = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    const double largest = std::fmax(std::fabs(c[0]), std::fmax(std::fabs(c[1]), std::fabs(c[2])));
    if (s >= 1.0 || std::sqrt(1.0 - s) < largest)
      continue;  // w must stay the largest
    const Quat q{static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
                 static_cast<float>(std::sqrt(1.0 - s))};
    Quat back;
    ASSERT_EQ(dequantize_rotation(quantize_rotation(q), back), DecodeError::kNone);
    worst = std::fmax(worst, angle_between_deg(q, back));
  }
  std::printf(
      "[ rotation err ] smallest-three 2+3x9 bits: mean %.4f deg (random), worst %.4f deg\n",
      sum / kRandom, worst);
  EXPECT_LT(worst, 0.56);
}

TEST(RotationQuantisation, IdentityAndAxisRotationsAreExact) {
  const Quat exact[] = {{0, 0, 0, 1}, {0, 1, 0, 0}, {1, 0, 0, 0}, {0, 0, 1, 0}};
  for (const Quat& q : exact) {
    Quat back;
    ASSERT_EQ(dequantize_rotation(quantize_rotation(q), back), DecodeError::kNone);
    EXPECT_EQ(back, q);
  }
  Quat back;  // q and -q are the same rotation: the largest component comes back positive
  ASSERT_EQ(dequantize_rotation(quantize_rotation({0, 0, 0, -1}), back), DecodeError::kNone);
  EXPECT_EQ(back, (Quat{0, 0, 0, 1}));
}

TEST(BinaryFrame, EncodeRefusesTooManyAvatarsBadValuesAndSmallBuffers) {
  std::vector<AvatarState> many(kMaxAvatarsPerFrame + 1, typical_avatar(1));
  Bytes big(measure_frame(many));
  EXPECT_EQ(encode_frame({}, many, big).error, EncodeError::kTooManyAvatars);
  std::vector<AvatarState> one = {typical_avatar(1)};
  Bytes b(measure_frame(one));
  one[0].root_position_ws.x = 40.f;
  EXPECT_EQ(encode_frame({}, one, b).error, EncodeError::kInvalidValue);
  one[0] = typical_avatar(1);
  one[0].rotations_ls[3] = {0, 0, 0, 0};
  EXPECT_EQ(encode_frame({}, one, b).error, EncodeError::kInvalidValue);
  one[0] = typical_avatar(1);
  Bytes small(b.size() - 1);
  EXPECT_EQ(encode_frame({}, one, small).error, EncodeError::kBufferTooSmall);
}

TEST(BinaryFrame, DecodeRefusesAnAvatarCountThatTheBytesCannotHold) {
  std::vector<AvatarState> one = {typical_avatar(1)};
  Bytes b(measure_frame(one));
  ASSERT_TRUE(encode_frame({}, one, b).ok());
  b[2] = 2;  // claims two avatars, holds one
  Frame f;
  EXPECT_EQ(decode_frame(b, f), DecodeError::kTruncated);
}

TEST(BinaryFrame, EveryTruncationOfAValidFrameIsRefused) {
  std::vector<AvatarState> avatars = {typical_avatar(1), typical_avatar(2)};
  avatars[0].debug = BalanceDebug{};
  Bytes b(measure_frame(avatars));
  ASSERT_TRUE(encode_frame({}, avatars, b).ok());
  for (std::size_t n = 0; n < b.size(); ++n) {
    Frame f;
    EXPECT_NE(decode_frame(std::span<const std::uint8_t>(b.data(), n), f), DecodeError::kNone) << n;
  }
}

}  // namespace
