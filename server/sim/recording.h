// --record / --replay: a room's input stream in a small binary file, and its offline replay.
//
// File (little-endian): "EMBREC01", u32 tick_hz, u16 room length, room bytes; then records
//   u8 kind, u64 tick, payload:
//     1 join      u16 id, u16 name length, name, u8 sex, f32 mass_kg, u8 presence bits (1 height,
//                 2 avatar), f32 height_m, then with bit 2 u16 avatar length, avatar bytes (the
//                 join's display-only model, docs/protocol.md §3); files written before bit 2 hold
//                 0 or 1 there and read the same
//     2 leave     u16 id
//     3 calibrate u16 id, u8 presence bits (1 sex, 2 mass, 4 height, 8 proportions), u8 sex,
//                 f32 mass, f32 height, then with bit 8 the 16 proportions as f32 in the order of
//                 docs/protocol.md §3 (eye_height … middle_trunk_share)
//     4 pose      u16 id, u32 seq, f64 client_time_s, u8 valid_mask, 3 × (3 f32 position,
//                 4 f32 quat)
//     5 frame     u32 size, u64 FNV-1a 64 of the frame bytes
// Records of one tick come in the order the tick applied them (commands, poses, frame), so replay
// through the same Hub::run_tick reproduces the frames bit for bit.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "embody/core/motion_database.h"
#include "embody/proto/messages.h"

namespace embody::server {

std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes);

enum class RecordKind : std::uint8_t {
  kJoin = 1,
  kLeave = 2,
  kCalibrate = 3,
  kPose = 4,
  kFrame = 5
};

struct RecordEvent {
  RecordKind kind = RecordKind::kPose;
  std::uint64_t tick = 0;
  std::uint16_t avatar_id = 0;
  std::string name;
  proto::BodyProfile profile;
  std::optional<std::string> avatar;  ///< join: the model it named; none when absent or damaged
  proto::CalibrateMessage calibrate;
  proto::PoseMessage pose;
  std::uint32_t frame_size = 0;
  std::uint64_t frame_hash = 0;
};

class RecordWriter {
 public:
  RecordWriter() = default;
  ~RecordWriter() { close(); }
  RecordWriter(const RecordWriter&) = delete;
  RecordWriter& operator=(const RecordWriter&) = delete;

  bool open(const std::string& path, std::string_view room, int tick_hz);
  bool is_open() const { return file_ != nullptr; }
  /// `avatar`: the join's model (at most proto::kMaxAvatarBytes, as the codec admits it).
  void join(std::uint64_t tick, std::uint16_t id, std::string_view name,
            const proto::BodyProfile& profile, const std::optional<std::string>& avatar);
  void leave(std::uint64_t tick, std::uint16_t id);
  void calibrate(std::uint64_t tick, std::uint16_t id, const proto::CalibrateMessage& m);
  void pose(std::uint64_t tick, std::uint16_t id, const proto::PoseMessage& pose);
  void frame(std::uint64_t tick, std::span<const std::uint8_t> bytes);
  void flush();
  void close();

 private:
  std::FILE* file_ = nullptr;
};

class RecordReader {
 public:
  ~RecordReader();
  /// Reads the header; false with `error` set when the file is missing or not a recording (or
  /// its tick rate or room name is one a server cannot have written).
  bool open(const std::string& path, std::string& error);
  /// False at the end of the file, or where it is damaged: a truncated record, an unknown kind,
  /// a join whose name the join codec would refuse (each treated as the end). A damaged avatar or
  /// proportions are dropped and the record kept.
  bool next(RecordEvent& out);
  const std::string& room() const { return room_; }
  int tick_hz() const { return tick_hz_; }

 private:
  std::FILE* file_ = nullptr;
  std::string room_;
  int tick_hz_ = 60;
};

struct ReplayResult {
  std::uint64_t ticks = 0;
  std::uint64_t frames = 0;
  std::uint64_t mismatches = 0;
  std::uint64_t first_mismatch_tick = 0;
  std::string error;  ///< non-empty when the file could not be replayed
};

/// Plays a recording through a fresh Hub (same tick code, no network, no clock), compares every
/// frame's hash with the recorded one, and optionally writes the frames (u32 size + bytes each).
/// `frame_debug` must match the recording server's --frame-debug, and `motion_database` its gait
/// (null: the rule gait; else a database built from the same clips), for the frames to match.
ReplayResult replay_recording(const std::string& path, const std::string& frames_out,
                              bool frame_debug = false,
                              const core::MotionDatabase* motion_database = nullptr);

}  // namespace embody::server
