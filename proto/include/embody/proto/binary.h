// Binary codecs: the client → server pose (type 1) and the server → client frame (type 2).
// Little-endian; layouts in docs/protocol.md. Encoders write into caller-owned buffers and never
// allocate; measure_*() gives the exact size. Decoders never throw and return a DecodeError.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "embody/proto/messages.h"

namespace embody::proto {

// Reads the version and type bytes of any binary message: kTruncated below 2 bytes, kBadVersion,
// kUnknownType. Use it to dispatch before decode_pose_binary / decode_frame.
DecodeError peek_binary_type(std::span<const std::uint8_t> bytes, BinaryType& out) noexcept;

// ---- Pose (client → server) ----

constexpr std::size_t measure_pose_binary() noexcept {
  return kPoseBinaryBytes;
}
// kInvalidValue if a valid device holds NaN/Inf, a position beyond kMaxPositionAbsM, a non-unit
// quaternion, if client_time_s is negative or not finite, or valid_mask has bits 3–7 set.
EncodeResult encode_pose_binary(const PoseMessage& pose, std::span<std::uint8_t> out) noexcept;
// Validates everything the server must check before a pose reaches the solver: size (exactly
// kPoseBinaryBytes: kTruncated / kTrailingBytes; above kMaxClientMessageBytes kOversized), version,
// type (a frame gives kUnexpectedType), reserved bits, finite numbers, position range, unit
// quaternions (|‖q‖ − 1| ≤ 1e-3 in double). Jumps between poses are the server's to judge.
DecodeError decode_pose_binary(std::span<const std::uint8_t> bytes, PoseMessage& out) noexcept;

// ---- Frame (server → client) ----

// Exact encoded size of one avatar: kAvatarBaseBytes (93) + 2 with step progress + 12 with debug.
std::size_t measure_avatar(const AvatarState& avatar) noexcept;
std::size_t measure_frame(std::span<const AvatarState> avatars) noexcept;
// Encodes the frame once; the server hands the same bytes to every member. Rotations are
// normalised, canonicalised (largest component positive) and quantised smallest-three; positions
// rounded to 1 mm; step progress clamped to [0, 1] and rounded to 1/255.
// kTooManyAvatars above kMaxAvatarsPerFrame; kInvalidValue for NaN/Inf, positions beyond ±32 m or
// a zero quaternion; kBufferTooSmall if out.size() < measure_frame(avatars).
EncodeResult encode_frame(const FrameHeader& header, std::span<const AvatarState> avatars,
                          std::span<std::uint8_t> out) noexcept;
// Decodes a whole frame (allocates out.avatars; for clients). kOversized above
// kMaxServerMessageBytes, kOutOfRange for > 64 avatars, a foot state 3, reserved flag bits or a
// rotation code 511; kNonUnitQuaternion when the three components' squares sum above 1.
DecodeError decode_frame(std::span<const std::uint8_t> bytes, Frame& out);

// Quantisation helpers, exposed for tests and tools. A code packs index (2 bits, high) and three
// 9-bit component codes; decode gives a unit quaternion with the dropped component >= 0.
std::uint32_t quantize_rotation(const Quat& q) noexcept;  // q must be non-zero and finite
DecodeError dequantize_rotation(std::uint32_t code, Quat& out) noexcept;

}  // namespace embody::proto
