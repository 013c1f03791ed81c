// Wire constants, limits, close codes and error values of the Embody protocol, version 1.
// docs/protocol.md is the specification; this header mirrors its tables. Depends on the standard
// library only.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace embody::proto {

// ---- Versioning and transport ----------------------------------------------------------------

// Major protocol version. Every binary message starts with this byte; the join message carries it
// as "version"; the WebSocket subprotocol names it. A change that old peers cannot decode bumps it.
inline constexpr std::uint8_t kProtocolVersion = 1;
// The one WebSocket endpoint (HTTP GET, upgraded). The join token may ride in `?token=`.
inline constexpr std::string_view kEndpointPath = "/v1/avatar";
// Sec-WebSocket-Protocol value the client offers and the server selects.
inline constexpr std::string_view kSubprotocol = "embody.v1";

// ---- The humanoid (docs/conventions.md) ------------------------------------------------------

inline constexpr std::size_t kJointCount = 22;
// VRM 1.0 humanoid bone names in wire order (the index is the wire index).
inline constexpr std::array<std::string_view, kJointCount> kJointNames = {
    "hips",          "spine",         "chest",         "upperChest",    "neck",
    "head",          "leftShoulder",  "leftUpperArm",  "leftLowerArm",  "leftHand",
    "rightShoulder", "rightUpperArm", "rightLowerArm", "rightHand",     "leftUpperLeg",
    "leftLowerLeg",  "leftFoot",      "leftToes",      "rightUpperLeg", "rightLowerLeg",
    "rightFoot",     "rightToes"};
// Parent of each joint; -1 for the root (hips, whose parent is the avatar's model space).
inline constexpr std::array<std::int8_t, kJointCount> kJointParents = {
    -1, 0, 1, 2, 3, 4, 3, 6, 7, 8, 3, 10, 11, 12, 0, 14, 15, 16, 0, 18, 19, 20};

// Tracked devices and their validity bits (bit i of PoseMessage::valid_mask).
enum class Device : std::uint8_t { kHmd = 0, kLeft = 1, kRight = 2 };
inline constexpr std::size_t kDeviceCount = 3;
inline constexpr std::array<std::string_view, kDeviceCount> kDeviceNames = {"hmd", "left", "right"};

enum class FootState : std::uint8_t { kPlanted = 0, kStepping = 1, kResetting = 2 };
enum class Sex : std::uint8_t { kFemale = 0, kMale = 1 };

// ---- Limits (docs/protocol.md, "Limits") -----------------------------------------------------

// Largest message a client may send (text or binary). The server sets read_message_max to this;
// a larger message is closed with 1009.
inline constexpr std::size_t kMaxClientMessageBytes = 4096;
// Largest message the server sends (a welcome for a full room); clients size their reads to it.
inline constexpr std::size_t kMaxServerMessageBytes = 256 * 1024;
inline constexpr std::size_t kMaxAvatarsPerFrame = 64;  // also the most avatars in one room
inline constexpr std::size_t kMaxNameBytes = 64;        // display name, UTF-8 bytes
inline constexpr std::size_t kMaxIdentifierBytes = 64;  // room and user ids: [A-Za-z0-9_-]
inline constexpr std::size_t kMaxTokenBytes = 512;
inline constexpr std::size_t kMaxErrorMessageBytes = 256;
inline constexpr double kMaxPoseRateHz = 120.0;  // sustained; the server's token bucket
inline constexpr double kPoseBurst = 30.0;       // token bucket depth
inline constexpr std::uint32_t kMinTickRateHz = 30;
inline constexpr std::uint32_t kMaxTickRateHz = 120;
// Positions (poses, root, COM, COP) must lie within this many metres of the origin on every axis.
// The frame quantises positions to 1 mm in int16, hence the 32 m bound.
inline constexpr double kMaxPositionAbsM = 32.0;
// |‖q‖ − 1| above this is rejected as non-unit (norm computed in double).
inline constexpr double kUnitQuaternionTolerance = 1e-3;
// Rest offsets in a skeleton: each component within this many metres.
inline constexpr double kMaxRestOffsetAbsM = 2.0;
inline constexpr double kMinMassKg = 20.0, kMaxMassKg = 300.0;
inline constexpr double kMinHeightM = 1.0, kMaxHeightM = 2.5;

// ---- Binary layout ---------------------------------------------------------------------------

enum class BinaryType : std::uint8_t { kPose = 1, kFrame = 2 };
// Client → server pose: fixed size, little-endian (docs/protocol.md, "Pose").
inline constexpr std::size_t kPoseBinaryBytes = 100;
// Server → client frame header: version, type, avatar count, tick, server time.
inline constexpr std::size_t kFrameHeaderBytes = 16;
// Per avatar, without the optional parts: id 2, last seq 4, flags 1, root 6, rotations 80.
inline constexpr std::size_t kAvatarBaseBytes = 93;
inline constexpr std::size_t kAvatarStepProgressBytes = 2;  // present when flag bit 4 is set
inline constexpr std::size_t kAvatarDebugBytes = 12;        // COM + COP, when flag bit 5 is set
// Smallest-three: 2 bits index of the dropped (largest) component + 3 × 9 bits.
inline constexpr unsigned kRotationComponentBits = 9;
inline constexpr unsigned kRotationBits = 2 + 3 * kRotationComponentBits;
// Component code c in [0, 510] maps to (c − 255) · (1/√2) / 255; code 511 is invalid.
inline constexpr std::uint32_t kRotationCodeCenter = 255;
inline constexpr std::uint32_t kRotationCodeMax = 510;
inline constexpr double kPositionStepM = 0.001;  // root, COM, COP: int16 millimetres

// ---- Errors ----------------------------------------------------------------------------------

// Why a message was refused. Decoders never throw; they return one of these. The to_string names
// are stable: the golden vectors and the TypeScript/Python codecs use the same strings.
enum class DecodeError : std::uint8_t {
  kNone = 0,
  kTruncated,       // fewer bytes than the layout needs
  kOversized,       // larger than the direction's message limit
  kTrailingBytes,   // bytes left over after the layout (binary)
  kBadVersion,      // version byte / "version" field is not kProtocolVersion
  kUnknownType,     // binary type byte or JSON "type" not defined by this version
  kUnexpectedType,  // defined, but not valid in this direction (e.g. a frame sent to the server)
  kNotFinite,       // NaN or ±Inf in a number
  kNonUnitQuaternion,  // |‖q‖ − 1| > kUnitQuaternionTolerance, or a smallest-three code with Σc² >
                       // 1
  kOutOfRange,      // a number, enum, reserved bit, length or count outside its documented range
  kBadJson,         // not JSON, or not a JSON object
  kMissingField,    // a required field is absent
  kWrongFieldType,  // a field has the wrong JSON type
  kBadToken,        // a join token that does not parse (signature checking is the server's)
};
std::string_view to_string(DecodeError error) noexcept;

enum class EncodeError : std::uint8_t {
  kNone = 0,
  kBufferTooSmall,  // the caller's buffer is smaller than measure_*() said
  kTooManyAvatars,  // more than kMaxAvatarsPerFrame
  kInvalidValue,    // NaN/Inf, a position outside ±kMaxPositionAbsM, or a zero quaternion
};
std::string_view to_string(EncodeError error) noexcept;

struct EncodeResult {
  EncodeError error = EncodeError::kNone;
  std::size_t size = 0;  // bytes written when error == kNone
  bool ok() const noexcept { return error == EncodeError::kNone; }
};

// Stable codes of the JSON `error` message (server → client), sent before a close or on its own.
enum class ErrorCode : std::uint8_t {
  kBadMessage = 0,  // a message did not decode; `message` says why (a DecodeError name)
  kNotJoined,       // a pose or calibrate before join
  kAlreadyJoined,   // a second join on one connection
  kBadPose,         // a pose failed validation (non-fatal: the pose is dropped and counted)
  kRateLimited,     // poses above kMaxPoseRateHz (non-fatal: dropped)
  kRoomFull,
  kBadToken,
  kBadVersion,
  kInternal,
};
inline constexpr std::size_t kErrorCodeCount = 9;
std::string_view to_string(ErrorCode code) noexcept;
bool error_code_from_string(std::string_view text, ErrorCode& out) noexcept;

// WebSocket close codes. 1000–1011 are RFC 6455's; 4000–4999 are ours, in bands:
//   4000–4099 client error, 4100–4199 overload, 4200–4299 server error, 4900–4999 normal.
enum class CloseCode : std::uint16_t {
  kNormal = 1000,     // RFC 6455 normal closure
  kGoingAway = 1001,  // server shutting down (SIGINT/SIGTERM)
  kPolicyViolation = 1008,
  kMessageTooBig = 1009,  // a message above kMaxClientMessageBytes
  kInternalError = 1011,
  // 4000–4099: the client did something wrong; reconnecting unchanged will fail again.
  kProtocolError = 4000,  // generic: undecodable messages persist
  kBadToken = 4001,       // token missing, malformed, wrong signature, or room mismatch
  kBadOrigin = 4002,      // Origin not in the allowlist
  kTokenExpired = 4003,
  kUnsupportedVersion = 4004,
  kNotJoined = 4005,  // no join within the join timeout
  kAlreadyJoined = 4006,
  kInvalidInput = 4007,  // invalid poses persisted (see protocol.md)
  // 4100–4199: overload; retry later with backoff.
  kRateLimited = 4100,   // sustained pose rate far above the limit
  kSlowConsumer = 4101,  // the client stopped reading frames
  kRoomFull = 4102,
  kServerFull = 4103,
  // 4200–4299: the server failed.
  kServerError = 4200,
  // 4900–4999: normal, not an error.
  kLeft = 4900,         // the client sent leave
  kReplaced = 4901,     // the same user joined from another connection
  kIdleTimeout = 4902,  // no pose for the idle timeout
};
std::string_view to_string(CloseCode code) noexcept;

}  // namespace embody::proto
