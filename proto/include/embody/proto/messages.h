// Plain message structs of the Embody protocol. No behaviour here: codecs live in binary.h and
// text.h. Spaces and units follow docs/conventions.md (_ws world, _ls parent space, metres,
// seconds); quaternions are x, y, z, w as on the wire.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "embody/proto/wire.h"

namespace embody::proto {

struct Vec3 {
  float x = 0.f, y = 0.f, z = 0.f;
  friend bool operator==(const Vec3&, const Vec3&) = default;
};

struct Quat {
  float x = 0.f, y = 0.f, z = 0.f, w = 1.f;
  friend bool operator==(const Quat&, const Quat&) = default;
};

// ---- Client → server ---------------------------------------------------------------------

struct DevicePose {
  Vec3 position_ws;
  Quat orientation_ws;  // unit; identity looks down −Z (OpenXR/WebXR)
  friend bool operator==(const DevicePose&, const DevicePose&) = default;
};

// One sample of the three tracked devices. Binary (type 1) or JSON ("type":"pose").
struct PoseMessage {
  std::uint32_t seq = 0;        // client's counter, +1 per pose; echoed as last_seq in frames
  double client_time_s = 0.0;   // client clock, seconds, finite and >= 0; for latency only
  std::uint8_t valid_mask = 0;  // bit 0 hmd, 1 left, 2 right; bits 3–7 must be 0
  // Indexed by Device. A device whose bit is clear is zero position + identity orientation after
  // decoding, whatever was sent (its bytes are not validated).
  std::array<DevicePose, kDeviceCount> devices{};

  bool is_valid(Device d) const noexcept { return (valid_mask >> static_cast<unsigned>(d)) & 1u; }
  friend bool operator==(const PoseMessage&, const PoseMessage&) = default;
};

struct BodyProfile {
  Sex sex = Sex::kFemale;
  float mass_kg = 70.f;           // [kMinMassKg, kMaxMassKg]
  std::optional<float> height_m;  // [kMinHeightM, kMaxHeightM]; absent: from the HMD at calibrate
  friend bool operator==(const BodyProfile&, const BodyProfile&) = default;
};

struct JoinMessage {
  std::uint32_t version = kProtocolVersion;  // must equal kProtocolVersion (else kBadVersion)
  std::string room;                          // identifier: 1–64 of [A-Za-z0-9_-]
  std::string name;                          // display name: 1–64 UTF-8 bytes
  std::optional<std::string> token;          // join token (token.h); may instead ride in ?token=
  BodyProfile profile;
  // The avatar model the user shows (a URL or a model's name), display only: the server relays it
  // and never fetches it. 1–kMaxAvatarBytes UTF-8 bytes without control characters; JSON "avatar".
  std::optional<std::string> avatar = std::nullopt;
  friend bool operator==(const JoinMessage&, const JoinMessage&) = default;
};

// The proportions of the humanoid a user wears (e.g. measured from their VRM model), each a
// fraction of that humanoid's stature; JSON "proportions" of a calibrate, every field required.
// Valid (else kOutOfRange): every field finite in [0, 1]; ankle_height, the widths and the lengths
// > 0; heights in order ankle < knee < hip < shoulder <= neck < chin < eye; the two trunk shares
// sum to less than 1. docs/protocol.md §3 "The avatar's proportions" gives each field's landmark.
struct Proportions {
  float eye_height = 0.f;       // the eyes (where the HMD sits)
  float chin_height = 0.f;      // the head joint
  float neck_height = 0.f;      // the neck joint
  float shoulder_height = 0.f;  // the upper arm joints
  float hip_height = 0.f;       // the hip (upper leg) joints
  float knee_height = 0.f;
  float ankle_height = 0.f;
  float shoulder_width = 0.f;  // between the upper arm joints
  float hip_width = 0.f;       // the hip joints are a quarter of it either side of the middle
  float upper_arm_length = 0.f;
  float forearm_length = 0.f;
  float hand_length = 0.f;
  float foot_length = 0.f;         // the toes joint is 0.55 of it in front of the ankle
  float eye_forward = 0.f;         // the eyes in front of the head joint (may be 0)
  float upper_trunk_share = 0.f;   // of hip joints to neck: chest to neck (may be 0)
  float middle_trunk_share = 0.f;  // spine to chest (may be 0)
  friend bool operator==(const Proportions&, const Proportions&) = default;
};

// True when `p` is valid as described above (the decoders' check, shared by the server).
bool valid(const Proportions& p);

// Re-measure the user: the server takes height from the current HMD pose unless height_m is given.
// Any field given replaces the profile's; proportions, once given, stay until the next ones.
struct CalibrateMessage {
  std::optional<Sex> sex;
  std::optional<float> mass_kg;
  std::optional<float> height_m;
  std::optional<Proportions> proportions = std::nullopt;
  friend bool operator==(const CalibrateMessage&, const CalibrateMessage&) = default;
};

struct LeaveMessage {
  friend bool operator==(const LeaveMessage&, const LeaveMessage&) = default;
};

// Latency probe: the server answers with PongMessage echoing client_time_s.
struct PingMessage {
  double client_time_s = 0.0;
  friend bool operator==(const PingMessage&, const PingMessage&) = default;
};

using ClientMessage =
    std::variant<JoinMessage, CalibrateMessage, LeaveMessage, PoseMessage, PingMessage>;

// ---- Server → client ---------------------------------------------------------------------

// Rest offsets of the 22 joints, each in its parent's space (metres), scaled to the user.
// Joint 0 (hips) is relative to the model origin on the floor. Names and parents are fixed
// (kJointNames, kJointParents) and are written out in the JSON for self-description.
struct Skeleton {
  std::array<Vec3, kJointCount> rest_offsets_ls{};
  friend bool operator==(const Skeleton&, const Skeleton&) = default;
};

struct AvatarInfo {
  std::uint16_t id = 0;  // server-assigned, 1–65535, unique in the room while connected
  std::string name;
  BodyProfile profile;
  Skeleton skeleton;
  // Where the headset sits on this avatar: the point between the eyes relative to the head joint,
  // in the head joint's frame (+Y up, +Z forward, as the rest pose), metres. JSON "eyes"; optional
  // (a 1.0 server may not send it), every field within kMaxRestOffsetAbsM.
  std::optional<Vec3> eyes;
  // The avatar model its join named (JoinMessage::avatar), relayed unchanged; JSON "avatar".
  std::optional<std::string> avatar = std::nullopt;
  friend bool operator==(const AvatarInfo&, const AvatarInfo&) = default;
};

struct WelcomeMessage {
  std::uint16_t avatar_id = 0;  // yours
  std::string room;
  std::uint32_t tick_rate_hz = 60;  // [kMinTickRateHz, kMaxTickRateHz]
  double server_time_s = 0.0;
  std::vector<AvatarInfo> avatars;  // everyone in the room, you included; at most 64
  friend bool operator==(const WelcomeMessage&, const WelcomeMessage&) = default;
};

struct AvatarJoinedMessage {
  AvatarInfo avatar;
  friend bool operator==(const AvatarJoinedMessage&, const AvatarJoinedMessage&) = default;
};
// Sent after a calibrate changed someone's profile or skeleton.
struct AvatarUpdatedMessage {
  AvatarInfo avatar;
  friend bool operator==(const AvatarUpdatedMessage&, const AvatarUpdatedMessage&) = default;
};
struct AvatarLeftMessage {
  std::uint16_t id = 0;
  friend bool operator==(const AvatarLeftMessage&, const AvatarLeftMessage&) = default;
};
struct ErrorMessage {
  ErrorCode code = ErrorCode::kBadMessage;
  std::string message;  // for humans, at most kMaxErrorMessageBytes; do not parse
  friend bool operator==(const ErrorMessage&, const ErrorMessage&) = default;
};
struct PongMessage {
  double client_time_s = 0.0;  // echoed from the ping
  double server_time_s = 0.0;
  friend bool operator==(const PongMessage&, const PongMessage&) = default;
};

using ServerMessage = std::variant<WelcomeMessage, AvatarJoinedMessage, AvatarUpdatedMessage,
                                   AvatarLeftMessage, ErrorMessage, PongMessage>;

// ---- The binary frame ----------------------------------------------------------------------

// Centre of mass and centre of pressure (the paper's Fig. 3), world space, quantised to 1 mm.
struct BalanceDebug {
  Vec3 com_ws;
  Vec3 cop_ws;
  friend bool operator==(const BalanceDebug&, const BalanceDebug&) = default;
};

// One avatar's solved body in a frame.
struct AvatarState {
  std::uint16_t avatar_id = 0;
  std::uint32_t last_seq = 0;  // seq of the latest pose applied for this avatar (0: none yet)
  Vec3 root_position_ws;       // hips, world space; quantised to 1 mm
  // LOCAL rotations: joint i relative to its parent (kJointParents). Joint 0 (hips) is relative
  // to world space (its parent is the world), so it includes the 180° yaw of conventions.md.
  // Quantised smallest-three, ≤ 0.4° per joint (docs/protocol.md gives the measured bound).
  std::array<Quat, kJointCount> rotations_ls{};
  std::array<FootState, 2> feet{FootState::kPlanted, FootState::kPlanted};  // [left, right]
  // Step progress t in [0, 1] per foot (Bézier parameter), quantised to 1/255.
  std::optional<std::array<float, 2>> step_progress;
  std::optional<BalanceDebug> debug;  // COM/COP for the debug overlay
  friend bool operator==(const AvatarState&, const AvatarState&) = default;
};

struct FrameHeader {
  std::uint32_t tick = 0;
  double server_time_s = 0.0;
  friend bool operator==(const FrameHeader&, const FrameHeader&) = default;
};

struct Frame {
  FrameHeader header;
  std::vector<AvatarState> avatars;
  friend bool operator==(const Frame&, const Frame&) = default;
};

}  // namespace embody::proto
