// Binary codecs. Each layout has one serialize() template over a raw "wire" struct that serves
// WriteStream, ReadStream and MeasureStream (so measure and encode cannot disagree); conversion
// between the wire struct and the public message does quantisation and validation.
// Quantisation rules are written so that C++, TypeScript and Python produce identical bytes:
// all arithmetic in IEEE double, rounding is floor(x + 0.5), operations in the order written.
#include <cmath>

#include "embody/proto/binary.h"
#include "stream.h"

namespace embody::proto {
namespace {

using detail::MeasureStream;
using detail::ReadStream;
using detail::WriteStream;

constexpr double kSqrtHalf =
    0.70710678118654752440;  // largest magnitude of a non-largest component

// floor(x) for finite |x| < 2^52, equal to std::floor for every such x except that -0.0 gives
// +0.0 (every caller adds or converts to an integer, where the two are the same). The baseline
// x86-64 ISA has no rounding instruction, so std::floor is a libm call: 66 of them per avatar in
// a frame. All callers stay far inside the range (at most ±32,000.5).
inline double floor_small(double x) noexcept {
  const double t = static_cast<double>(static_cast<std::int64_t>(x));
  return t > x ? t - 1.0 : t;
}

// ---- Checks shared by encode and decode ----

bool finite(float v) noexcept {
  return std::isfinite(v);
}

DecodeError check_position(const Vec3& p) noexcept {
  if (!finite(p.x) || !finite(p.y) || !finite(p.z))
    return DecodeError::kNotFinite;
  if (std::fabs(p.x) > kMaxPositionAbsM || std::fabs(p.y) > kMaxPositionAbsM ||
      std::fabs(p.z) > kMaxPositionAbsM) {
    return DecodeError::kOutOfRange;
  }
  return DecodeError::kNone;
}

DecodeError check_unit_quat(const Quat& q) noexcept {
  if (!finite(q.x) || !finite(q.y) || !finite(q.z) || !finite(q.w))
    return DecodeError::kNotFinite;
  const double x = q.x, y = q.y, z = q.z, w = q.w;
  const double norm = std::sqrt(x * x + y * y + z * z + w * w);
  if (std::fabs(norm - 1.0) > kUnitQuaternionTolerance)
    return DecodeError::kNonUnitQuaternion;
  return DecodeError::kNone;
}

DecodeError check_pose(const PoseMessage& pose) noexcept {
  if ((pose.valid_mask & ~unsigned{kPoseValidMaskBits}) != 0)
    return DecodeError::kOutOfRange;
  if (!std::isfinite(pose.client_time_s))
    return DecodeError::kNotFinite;
  if (pose.client_time_s < 0.0)
    return DecodeError::kOutOfRange;
  for (std::size_t i = 0; i < kDeviceCount; ++i) {
    if (!pose.is_valid(static_cast<Device>(i)))
      continue;
    if (auto e = check_position(pose.devices[i].position_ws); e != DecodeError::kNone)
      return e;
    if (auto e = check_unit_quat(pose.devices[i].orientation_ws); e != DecodeError::kNone)
      return e;
  }
  return DecodeError::kNone;
}

// ---- Pose: type 1, 100 bytes ----
// 0 u8 version | 1 u8 type | 2 u8 valid_mask | 3 u8 reserved (0) | 4 u32 seq | 8 f64 client time
// 16 + 28·i: device i (hmd, left, right): f32 px py pz, f32 qx qy qz qw

template <typename S>
void serialize_pose(S& s, PoseMessage& p, std::uint8_t& version, std::uint8_t& type,
                    std::uint8_t& reserved) {
  if constexpr (S::kIsReading) {
    version = s.u8();
    type = s.u8();
    p.valid_mask = s.u8();
    reserved = s.u8();
    p.seq = s.u32();
    p.client_time_s = s.f64();
    for (auto& d : p.devices) {
      d.position_ws = {s.f32(), s.f32(), s.f32()};
      d.orientation_ws = {s.f32(), s.f32(), s.f32(), s.f32()};
    }
  } else {
    s.u8(version);
    s.u8(type);
    s.u8(p.valid_mask);
    s.u8(reserved);
    s.u32(p.seq);
    s.f64(p.client_time_s);
    for (auto& d : p.devices) {
      s.f32(d.position_ws.x), s.f32(d.position_ws.y), s.f32(d.position_ws.z);
      s.f32(d.orientation_ws.x), s.f32(d.orientation_ws.y), s.f32(d.orientation_ws.z);
      s.f32(d.orientation_ws.w);
    }
  }
}

// ---- Frame: type 2 ----
// Header (16): u8 version | u8 type | u16 avatar count | u32 tick | f64 server time
// Avatar: u16 id | u32 last seq | u8 flags | i16×3 root mm | 22 × 29-bit rotations, padded to a
//   byte (80) | [u8×2 step progress if flags bit 4] | [i16×3 COM mm, i16×3 COP mm if flags bit 5]
// flags: bits 0–1 left foot state, 2–3 right foot state, 4 step progress, 5 debug, 6–7 zero.

constexpr std::uint8_t kFlagStepProgress = kFrameFlagStepProgress;
constexpr std::uint8_t kFlagDebug = kFrameFlagDebug;
constexpr std::uint8_t kFlagReserved = kFrameFlagReserved;
constexpr unsigned kFootMask = (1u << kFrameFootStateBits) - 1u;
constexpr double kProgressMax = kStepProgressCodeMax;
constexpr double kCodeCenter = kRotationCodeCenter;

struct WireAvatar {
  std::uint16_t id = 0;
  std::uint32_t last_seq = 0;
  std::uint8_t flags = 0;
  std::array<std::int16_t, 3> root_mm{};
  std::array<std::uint32_t, kJointCount> rotations{};
  std::array<std::uint8_t, 2> progress{};
  std::array<std::int16_t, 6> debug_mm{};
};

template <typename S>
void serialize_avatar(S& s, WireAvatar& a) {
  if constexpr (S::kIsReading) {
    a.id = s.u16();
    a.last_seq = s.u32();
    a.flags = s.u8();
    for (auto& v : a.root_mm)
      v = s.i16();
    for (auto& r : a.rotations)
      r = static_cast<std::uint32_t>(s.bits(kRotationBits));
    s.align();
    if (a.flags & kFlagStepProgress) {
      for (auto& v : a.progress)
        v = s.u8();
    }
    if (a.flags & kFlagDebug) {
      for (auto& v : a.debug_mm)
        v = s.i16();
    }
  } else {
    s.u16(a.id);
    s.u32(a.last_seq);
    s.u8(a.flags);
    for (auto v : a.root_mm)
      s.i16(v);
    for (auto r : a.rotations)
      s.bits(r, kRotationBits);
    s.align();
    if (a.flags & kFlagStepProgress) {
      for (auto v : a.progress)
        s.u8(v);
    }
    if (a.flags & kFlagDebug) {
      for (auto v : a.debug_mm)
        s.i16(v);
    }
  }
}

std::int16_t quantize_mm(float v) noexcept {
  const double mm = floor_small(static_cast<double>(v) * 1000.0 + 0.5);
  return static_cast<std::int16_t>(mm);  // range checked by check_position before
}
float dequantize_mm(std::int16_t mm) noexcept {
  return static_cast<float>(static_cast<double>(mm) / 1000.0);
}

EncodeError to_wire(const AvatarState& a, WireAvatar& w) noexcept {
  if (check_position(a.root_position_ws) != DecodeError::kNone)
    return EncodeError::kInvalidValue;
  if (a.debug && (check_position(a.debug->com_ws) != DecodeError::kNone ||
                  check_position(a.debug->cop_ws) != DecodeError::kNone)) {
    return EncodeError::kInvalidValue;
  }
  w.id = a.avatar_id;
  w.last_seq = a.last_seq;
  const auto left = static_cast<unsigned>(a.feet[0]), right = static_cast<unsigned>(a.feet[1]);
  if (left > 2 || right > 2)
    return EncodeError::kInvalidValue;
  w.flags = static_cast<std::uint8_t>(left | (right << kFrameFootStateBits));
  w.root_mm = {quantize_mm(a.root_position_ws.x), quantize_mm(a.root_position_ws.y),
               quantize_mm(a.root_position_ws.z)};
  for (std::size_t j = 0; j < kJointCount; ++j) {
    const Quat& q = a.rotations_ls[j];
    if (!finite(q.x) || !finite(q.y) || !finite(q.z) || !finite(q.w)) {
      return EncodeError::kInvalidValue;
    }
    if (q.x == 0.f && q.y == 0.f && q.z == 0.f && q.w == 0.f)
      return EncodeError::kInvalidValue;
    w.rotations[j] = quantize_rotation(q);
  }
  if (a.step_progress) {
    w.flags |= kFlagStepProgress;
    for (std::size_t i = 0; i < 2; ++i) {
      const float p = (*a.step_progress)[i];
      if (!finite(p))
        return EncodeError::kInvalidValue;
      const double c = p < 0.f ? 0.0 : (p > 1.f ? 1.0 : static_cast<double>(p));
      w.progress[i] = static_cast<std::uint8_t>(floor_small(c * kProgressMax + 0.5));
    }
  }
  if (a.debug) {
    w.flags |= kFlagDebug;
    const Vec3& c = a.debug->com_ws;
    const Vec3& p = a.debug->cop_ws;
    w.debug_mm = {quantize_mm(c.x), quantize_mm(c.y), quantize_mm(c.z),
                  quantize_mm(p.x), quantize_mm(p.y), quantize_mm(p.z)};
  }
  return EncodeError::kNone;
}

DecodeError check_mm(std::int16_t v) noexcept {
  return (v > kMaxPositionMm || v < -kMaxPositionMm) ? DecodeError::kOutOfRange
                                                     : DecodeError::kNone;
}

DecodeError from_wire(const WireAvatar& w, AvatarState& a) noexcept {
  if (w.id == 0)
    return DecodeError::kOutOfRange;
  if (w.flags & kFlagReserved)
    return DecodeError::kOutOfRange;
  const unsigned left = w.flags & kFootMask, right = (w.flags >> kFrameFootStateBits) & kFootMask;
  if (left > 2 || right > 2)
    return DecodeError::kOutOfRange;
  for (auto v : w.root_mm) {
    if (auto e = check_mm(v); e != DecodeError::kNone)
      return e;
  }
  a.avatar_id = w.id;
  a.last_seq = w.last_seq;
  a.feet = {static_cast<FootState>(left), static_cast<FootState>(right)};
  a.root_position_ws = {dequantize_mm(w.root_mm[0]), dequantize_mm(w.root_mm[1]),
                        dequantize_mm(w.root_mm[2])};
  for (std::size_t j = 0; j < kJointCount; ++j) {
    if (auto e = dequantize_rotation(w.rotations[j], a.rotations_ls[j]); e != DecodeError::kNone) {
      return e;
    }
  }
  a.step_progress.reset();
  if (w.flags & kFlagStepProgress) {
    a.step_progress = std::array<float, 2>{static_cast<float>(w.progress[0] / kProgressMax),
                                           static_cast<float>(w.progress[1] / kProgressMax)};
  }
  a.debug.reset();
  if (w.flags & kFlagDebug) {
    for (auto v : w.debug_mm) {
      if (auto e = check_mm(v); e != DecodeError::kNone)
        return e;
    }
    const auto& d = w.debug_mm;
    a.debug = BalanceDebug{{dequantize_mm(d[0]), dequantize_mm(d[1]), dequantize_mm(d[2])},
                           {dequantize_mm(d[3]), dequantize_mm(d[4]), dequantize_mm(d[5])}};
  }
  return DecodeError::kNone;
}

}  // namespace

// ---- Rotations: smallest three ----

// The rule (protocol.md; the TypeScript and Python codecs do the same): c_i = q_i / ‖q‖ in double,
// largest = first index of the largest |c_i|, sign of that component, and each other component
// coded as floor(sign · c_i · 255 / (1/√2) + 0.5) + 255, clamped to [0, 510].
//
// Computed here with one division per quaternion instead of seven, giving the same bytes:
//  - The largest component is chosen on the raw float components: distinct floats differ by at
//    least 2^-24 relatively, far more than one rounding of the division by the common norm, so
//    |q_i| > |q_j| exactly when |q_i/‖q‖| > |q_j/‖q‖| in double, and ties stay ties.
//  - sign · q_i · (255 / (1/√2) / ‖q‖) and the rule's sign · (q_i / ‖q‖) · 255 / (1/√2) are each a
//    few roundings (< 4 · 2^-53 relative) from the same real number of magnitude ≤ 361, so they
//    differ by < 1e-12. Their floor (after + 0.5) can only differ when the value lies within that
//    distance of an integer; then the rule's own expression is evaluated.
std::uint32_t quantize_rotation(const Quat& q) noexcept {
  const double c[4] = {q.x, q.y, q.z, q.w};
  const double norm = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
  std::uint32_t largest = 0;
  for (std::uint32_t i = 1; i < 4; ++i) {
    if (std::fabs(c[i]) > std::fabs(c[largest]))
      largest = i;
  }
  const double sign = c[largest] < 0.0 ? -1.0 : 1.0;
  constexpr double kScale = kCodeCenter / kSqrtHalf;
  const double k = kScale / norm;
  std::uint32_t code = largest << (3 * kRotationComponentBits);
  unsigned shift = 2 * kRotationComponentBits;
  for (std::uint32_t i = 0; i < 4; ++i) {
    if (i == largest)
      continue;
    const double y = sign * c[i] * k + 0.5;
    double v = floor_small(y);
    if (y - v < 1e-9 || y - v > 1.0 - 1e-9) {  // near a rounding edge: the rule, literally
      const double scaled = sign * (c[i] / norm) * kCodeCenter / kSqrtHalf;
      v = floor_small(scaled + 0.5);
    }
    v += kCodeCenter;
    if (v < 0.0)
      v = 0.0;
    if (v > static_cast<double>(kRotationCodeMax))
      v = static_cast<double>(kRotationCodeMax);
    code |= static_cast<std::uint32_t>(v) << shift;
    shift -= kRotationComponentBits;
  }
  return code;
}

DecodeError dequantize_rotation(std::uint32_t code, Quat& out) noexcept {
  const std::uint32_t largest =
      (code >> (3 * kRotationComponentBits)) & ((1u << kRotationIndexBits) - 1u);
  double c[4] = {0, 0, 0, 0};
  unsigned shift = 2 * kRotationComponentBits;
  double sum = 0.0;
  for (std::uint32_t i = 0; i < 4; ++i) {
    if (i == largest)
      continue;
    const std::uint32_t v = (code >> shift) & ((1u << kRotationComponentBits) - 1u);
    shift -= kRotationComponentBits;
    if (v > kRotationCodeMax)
      return DecodeError::kOutOfRange;
    c[i] = (static_cast<double>(v) - kCodeCenter) * kSqrtHalf / kCodeCenter;
    sum = sum + c[i] * c[i];
  }
  if (sum > 1.0)
    return DecodeError::kNonUnitQuaternion;
  c[largest] = std::sqrt(1.0 - sum);
  out = {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
         static_cast<float>(c[3])};
  return DecodeError::kNone;
}

// ---- Public entry points ----

DecodeError peek_binary_type(std::span<const std::uint8_t> bytes, BinaryType& out) noexcept {
  if (bytes.size() < 2)
    return DecodeError::kTruncated;
  if (bytes[0] != kProtocolVersion)
    return DecodeError::kBadVersion;
  if (bytes[1] != static_cast<std::uint8_t>(BinaryType::kPose) &&
      bytes[1] != static_cast<std::uint8_t>(BinaryType::kFrame)) {
    return DecodeError::kUnknownType;
  }
  out = static_cast<BinaryType>(bytes[1]);
  return DecodeError::kNone;
}

EncodeResult encode_pose_binary(const PoseMessage& pose, std::span<std::uint8_t> out) noexcept {
  if (check_pose(pose) != DecodeError::kNone)
    return {EncodeError::kInvalidValue, 0};
  if (out.size() < kPoseBinaryBytes)
    return {EncodeError::kBufferTooSmall, 0};
  PoseMessage p = pose;
  for (std::size_t i = 0; i < kDeviceCount; ++i) {
    if (!p.is_valid(static_cast<Device>(i)))
      p.devices[i] = DevicePose{};
  }
  std::uint8_t version = kProtocolVersion, type = static_cast<std::uint8_t>(BinaryType::kPose),
               reserved = 0;
  WriteStream s(out);
  serialize_pose(s, p, version, type, reserved);
  return {EncodeError::kNone, s.size()};
}

DecodeError decode_pose_binary(std::span<const std::uint8_t> bytes, PoseMessage& out) noexcept {
  if (bytes.size() > kMaxClientMessageBytes)
    return DecodeError::kOversized;
  BinaryType type{};
  if (auto e = peek_binary_type(bytes, type); e != DecodeError::kNone)
    return e;
  if (type != BinaryType::kPose)
    return DecodeError::kUnexpectedType;
  if (bytes.size() < kPoseBinaryBytes)
    return DecodeError::kTruncated;
  if (bytes.size() > kPoseBinaryBytes)
    return DecodeError::kTrailingBytes;
  PoseMessage p;
  std::uint8_t version = 0, type_byte = 0, reserved = 0;
  ReadStream s(bytes);
  serialize_pose(s, p, version, type_byte, reserved);
  if (!s.ok())
    return s.error();
  if (reserved != 0)
    return DecodeError::kOutOfRange;
  for (std::size_t i = 0; i < kDeviceCount; ++i) {
    if (!p.is_valid(static_cast<Device>(i)))
      p.devices[i] = DevicePose{};
  }
  if (auto e = check_pose(p); e != DecodeError::kNone)
    return e;
  out = p;
  return DecodeError::kNone;
}

std::size_t measure_avatar(const AvatarState& avatar) noexcept {
  WireAvatar w;
  if (avatar.step_progress)
    w.flags |= kFlagStepProgress;
  if (avatar.debug)
    w.flags |= kFlagDebug;
  MeasureStream s;
  serialize_avatar(s, w);
  return s.size();
}

std::size_t measure_frame(std::span<const AvatarState> avatars) noexcept {
  std::size_t n = kFrameHeaderBytes;
  for (const auto& a : avatars)
    n += measure_avatar(a);
  return n;
}

EncodeResult encode_frame(const FrameHeader& header, std::span<const AvatarState> avatars,
                          std::span<std::uint8_t> out) noexcept {
  if (avatars.size() > kMaxAvatarsPerFrame)
    return {EncodeError::kTooManyAvatars, 0};
  if (!std::isfinite(header.server_time_s) || header.server_time_s < 0.0) {
    return {EncodeError::kInvalidValue, 0};
  }
  if (out.size() < measure_frame(avatars))
    return {EncodeError::kBufferTooSmall, 0};
  WriteStream s(out);
  s.u8(kProtocolVersion);
  s.u8(static_cast<std::uint8_t>(BinaryType::kFrame));
  s.u16(static_cast<std::uint16_t>(avatars.size()));
  s.u32(header.tick);
  s.f64(header.server_time_s);
  for (const auto& a : avatars) {
    if (a.avatar_id == 0)
      return {EncodeError::kInvalidValue, 0};
    WireAvatar w;
    if (auto e = to_wire(a, w); e != EncodeError::kNone)
      return {e, 0};
    serialize_avatar(s, w);
  }
  if (s.overflowed())
    return {EncodeError::kBufferTooSmall, 0};
  return {EncodeError::kNone, s.size()};
}

DecodeError decode_frame(std::span<const std::uint8_t> bytes, Frame& out) {
  if (bytes.size() > kMaxServerMessageBytes)
    return DecodeError::kOversized;
  BinaryType type{};
  if (auto e = peek_binary_type(bytes, type); e != DecodeError::kNone)
    return e;
  if (type != BinaryType::kFrame)
    return DecodeError::kUnexpectedType;
  if (bytes.size() < kFrameHeaderBytes)
    return DecodeError::kTruncated;
  ReadStream s(bytes);
  s.u8();
  s.u8();
  const std::uint16_t count = s.u16();
  Frame frame;
  frame.header.tick = s.u32();
  frame.header.server_time_s = s.f64();
  if (!std::isfinite(frame.header.server_time_s))
    return DecodeError::kNotFinite;
  if (frame.header.server_time_s < 0.0)
    return DecodeError::kOutOfRange;
  if (count > kMaxAvatarsPerFrame)
    return DecodeError::kOutOfRange;
  // Each avatar needs at least kAvatarBaseBytes: refuse early instead of allocating for a lie.
  if (s.remaining() < std::size_t{count} * kAvatarBaseBytes)
    return DecodeError::kTruncated;
  frame.avatars.resize(count);
  for (auto& a : frame.avatars) {
    WireAvatar w;
    serialize_avatar(s, w);
    if (!s.ok())
      return s.error();
    if (auto e = from_wire(w, a); e != DecodeError::kNone)
      return e;
  }
  if (s.remaining() != 0)
    return DecodeError::kTrailingBytes;
  out = std::move(frame);
  return DecodeError::kNone;
}

}  // namespace embody::proto
