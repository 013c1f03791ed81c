// Behaviour of the binary pose and frame codecs (proto/include/embody/proto/binary.h).
#include "embody/proto/binary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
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

// The encoder packs bits a byte at a time and rounds without libm; these are the layout and the
// rounding rules of docs/protocol.md written the slow, literal way (std::floor, bit by bit). The
// two must give identical bytes for every input, including negative zeros, exact halves, values
// at the clamps and every foot / progress / debug combination.
std::uint32_t reference_rotation_code(const Quat& q) {
  double c[4] = {q.x, q.y, q.z, q.w};
  const double norm = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
  int largest = 0;
  for (int i = 0; i < 4; ++i) {
    c[i] = c[i] / norm;
    if (std::fabs(c[i]) > std::fabs(c[largest]))
      largest = i;
  }
  const double sign = c[largest] < 0.0 ? -1.0 : 1.0;
  std::uint32_t code = static_cast<std::uint32_t>(largest) << 27;
  int shift = 18;
  for (int i = 0; i < 4; ++i) {
    if (i == largest)
      continue;
    double v = std::floor(sign * c[i] * 255.0 / 0.70710678118654752440 + 0.5) + 255.0;
    v = std::fmin(510.0, std::fmax(0.0, v));
    code |= static_cast<std::uint32_t>(v) << shift;
    shift -= 9;
  }
  return code;
}

Bytes reference_frame(std::uint32_t tick, double time_s, const std::vector<AvatarState>& avatars) {
  Bytes out;
  auto le = [&](std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i)
      out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  auto mm = [](float v) {
    return static_cast<std::uint16_t>(
        static_cast<std::int16_t>(std::floor(static_cast<double>(v) * 1000.0 + 0.5)));
  };
  le(1, 1);
  le(2, 1);
  le(avatars.size(), 2);
  le(tick, 4);
  double t = time_s;
  std::uint64_t tb;
  std::memcpy(&tb, &t, 8);
  le(tb, 8);
  for (const AvatarState& a : avatars) {
    le(a.avatar_id, 2);
    le(a.last_seq, 4);
    unsigned flags = static_cast<unsigned>(a.feet[0]) | (static_cast<unsigned>(a.feet[1]) << 2);
    if (a.step_progress)
      flags |= 16;
    if (a.debug)
      flags |= 32;
    le(flags, 1);
    le(mm(a.root_position_ws.x), 2);
    le(mm(a.root_position_ws.y), 2);
    le(mm(a.root_position_ws.z), 2);
    std::vector<int> bits;
    for (const Quat& q : a.rotations_ls) {
      const std::uint32_t code = reference_rotation_code(q);
      for (int b = 0; b < 29; ++b)
        bits.push_back((code >> b) & 1);
    }
    while (bits.size() % 8)
      bits.push_back(0);
    for (std::size_t i = 0; i < bits.size(); i += 8) {
      unsigned byte = 0;
      for (int b = 0; b < 8; ++b)
        byte |= static_cast<unsigned>(bits[i + b]) << b;
      out.push_back(static_cast<std::uint8_t>(byte));
    }
    if (a.step_progress) {
      for (float p : *a.step_progress) {
        const double c = p < 0.f ? 0.0 : (p > 1.f ? 1.0 : static_cast<double>(p));
        le(static_cast<std::uint8_t>(std::floor(c * 255.0 + 0.5)), 1);
      }
    }
    if (a.debug) {
      for (const Vec3* v : {&a.debug->com_ws, &a.debug->cop_ws}) {
        le(mm(v->x), 2);
        le(mm(v->y), 2);
        le(mm(v->z), 2);
      }
    }
  }
  return out;
}

// quantize_rotation takes shortcuts (one division, the largest component picked on the raw
// floats); its codes must be the rule's for every quaternion, above all those whose scaled
// components land exactly on, or a rounding away from, a code boundary.
TEST(RotationQuantisation, CodesEqualTheLiteralRuleIncludingRoundingEdges) {
  std::mt19937_64 rng(20261213);
  std::uniform_int_distribution<int> code(-255, 255);
  std::uniform_int_distribution<int> nudge(-3, 3);
  const double step = 0.70710678118654752440 / 255.0;
  std::size_t checked = 0;
  auto check = [&](const Quat& q) {
    ASSERT_EQ(quantize_rotation(q), reference_rotation_code(q))
        << q.x << " " << q.y << " " << q.z << " " << q.w;
    ++checked;
  };
  for (int i = 0; i < 300000; ++i) {
    const Quat r = random_unit_quat(rng);
    check(r);
    check({-r.x, -r.y, -r.z, -r.w});
    check({r.x * 3.f, r.y * 3.f, r.z * 3.f, r.w * 3.f});  // not normalised
    // Components half-way between two codes (the floor(x + 0.5) edge), nudged by a few float
    // ulps either side, with the fourth component the largest.
    float c[3];
    for (float& v : c) {
      v = static_cast<float>((code(rng) + 0.5) * step);
      for (int k = nudge(rng); k != 0; k += k > 0 ? -1 : 1)
        v = std::nextafter(v, k > 0 ? 1.f : -1.f);
    }
    const double s = double{c[0]} * c[0] + double{c[1]} * c[1] + double{c[2]} * c[2];
    if (s >= 1.0)
      continue;
    const float w = static_cast<float>(std::sqrt(1.0 - s));
    check({c[0], c[1], c[2], w});
    check({w, c[0], -c[1], c[2]});
    check({c[0], -w, c[1], c[2]});
  }
  // Ties for the largest component: the first index wins, whatever the signs.
  for (const Quat& q : {Quat{0.5f, 0.5f, 0.5f, 0.5f}, Quat{-0.5f, 0.5f, -0.5f, 0.5f},
                        Quat{0.f, 0.70710677f, -0.70710677f, 0.f}, Quat{-1.f, 0.f, 0.f, -0.f},
                        Quat{1e-30f, -1e-30f, 1e-30f, 1e-30f}, Quat{3e38f, 3e38f, -1.f, 0.f}}) {
    check(q);
  }
  std::printf("[ rotation codes ] %zu quaternions equal to the literal rule\n", checked);
}

TEST(BinaryFrame, EncoderBytesEqualTheLiteralReferenceEncoding) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<float> pos(-32.f, 32.f), unit(-0.2f, 1.2f);
  std::uniform_int_distribution<int> pick(0, 9);
  const float specials[] = {-0.f, 0.f, 0.0005f, -0.0005f, 0.0015f, -0.0025f, 32.f, -32.f};
  for (int frame = 0; frame < 400; ++frame) {
    std::vector<AvatarState> avatars(1 + frame % kMaxAvatarsPerFrame);
    for (std::size_t i = 0; i < avatars.size(); ++i) {
      AvatarState& a = avatars[i];
      a.avatar_id = static_cast<std::uint16_t>(1 + i + frame);
      a.last_seq = static_cast<std::uint32_t>(rng());
      auto coord = [&] { return pick(rng) < 3 ? specials[pick(rng) % 8] : pos(rng); };
      a.root_position_ws = {coord(), coord(), coord()};
      for (auto& q : a.rotations_ls) {
        q = random_unit_quat(rng);
        switch (pick(rng)) {
          case 0:  // negative zeros, exact halves and axis rotations hit the rounding edges
            q = {-0.f, 0.5f, -0.5f, 0.70710677f};
            break;
          case 1:
            q = {0.f, -0.f, -1.f, 0.f};
            break;
          case 2:  // not normalised: the encoder normalises
            q = {q.x * 3.f, q.y * 3.f, q.z * 3.f, q.w * 3.f};
            break;
          default:
            break;
        }
      }
      a.feet = {static_cast<FootState>(pick(rng) % 3), static_cast<FootState>(pick(rng) % 3)};
      if (pick(rng) < 5)
        a.step_progress = std::array<float, 2>{unit(rng), pick(rng) < 2 ? -0.f : unit(rng)};
      if (pick(rng) < 2)
        a.debug = BalanceDebug{{coord(), coord(), coord()}, {coord(), coord(), coord()}};
    }
    const std::uint32_t tick = static_cast<std::uint32_t>(rng());
    const double time_s = tick / 60.0;
    Bytes b(measure_frame(avatars));
    const EncodeResult r = encode_frame({tick, time_s}, avatars, b);
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(b, reference_frame(tick, time_s, avatars)) << "frame " << frame;
    Frame decoded;
    ASSERT_EQ(decode_frame(b, decoded), DecodeError::kNone);
    ASSERT_EQ(decoded.avatars.size(), avatars.size());
    for (std::size_t i = 0; i < avatars.size(); ++i) {
      for (std::size_t j = 0; j < kJointCount; ++j) {
        Quat back;
        ASSERT_EQ(dequantize_rotation(quantize_rotation(avatars[i].rotations_ls[j]), back),
                  DecodeError::kNone);
        EXPECT_EQ(decoded.avatars[i].rotations_ls[j].x, back.x);
        EXPECT_EQ(decoded.avatars[i].rotations_ls[j].w, back.w);
      }
    }
  }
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
