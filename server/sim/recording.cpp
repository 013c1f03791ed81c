#include "sim/recording.h"

#include <array>
#include <bit>
#include <cstring>
#include <map>
#include <vector>

#include "embody/proto/token.h"
#include "embody/proto/wire.h"
#include "sim/hub.h"

namespace embody::server {
namespace {

constexpr char kMagic[8] = {'E', 'M', 'B', 'R', 'E', 'C', '0', '1'};

class Out {
 public:
  void u8(std::uint8_t v) { buf_.push_back(v); }
  void u16(std::uint16_t v) {
    for (int i = 0; i < 2; ++i)
      buf_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i)
      buf_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i)
      buf_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void bytes(std::string_view s) { buf_.insert(buf_.end(), s.begin(), s.end()); }
  void write_to(std::FILE* f) {
    if (f != nullptr && !buf_.empty())
      std::fwrite(buf_.data(), 1, buf_.size(), f);
    buf_.clear();
  }

 private:
  std::vector<std::uint8_t> buf_;
};

class In {
 public:
  explicit In(std::FILE* f) : f_(f) {}
  bool ok() const { return ok_; }
  void raw(void* p, std::size_t n) {
    if (ok_ && std::fread(p, 1, n, f_) != n)
      ok_ = false;
  }
  std::uint8_t u8() {
    std::uint8_t b[1] = {0};
    raw(b, 1);
    return b[0];
  }
  std::uint16_t u16() {
    std::uint8_t b[2] = {0, 0};
    raw(b, 2);
    return static_cast<std::uint16_t>(b[0] | (b[1] << 8));
  }
  std::uint32_t u32() {
    std::uint8_t b[4] = {};
    raw(b, 4);
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i)
      v = (v << 8) | b[i];
    return v;
  }
  std::uint64_t u64() {
    std::uint8_t b[8] = {};
    raw(b, 8);
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i)
      v = (v << 8) | b[i];
    return v;
  }
  float f32() { return std::bit_cast<float>(u32()); }
  double f64() { return std::bit_cast<double>(u64()); }
  std::string str(std::size_t n) {
    std::string s(n, '\0');
    if (n > 0)
      raw(s.data(), n);
    return s;
  }

 private:
  std::FILE* f_;
  bool ok_ = true;
};

void head(Out& o, RecordKind kind, std::uint64_t tick) {
  o.u8(static_cast<std::uint8_t>(kind));
  o.u64(tick);
}

// The proportions in the order a calibrate record stores them (docs/protocol.md §3).
constexpr std::size_t kProportionCount = 16;
std::array<float, kProportionCount> proportion_values(const proto::Proportions& p) {
  return {p.eye_height,  p.chin_height,      p.neck_height,       p.shoulder_height,
          p.hip_height,  p.knee_height,      p.ankle_height,      p.shoulder_width,
          p.hip_width,   p.upper_arm_length, p.forearm_length,    p.hand_length,
          p.foot_length, p.eye_forward,      p.upper_trunk_share, p.middle_trunk_share};
}
proto::Proportions proportions_from(const std::array<float, kProportionCount>& v) {
  proto::Proportions p;
  p.eye_height = v[0];
  p.chin_height = v[1];
  p.neck_height = v[2];
  p.shoulder_height = v[3];
  p.hip_height = v[4];
  p.knee_height = v[5];
  p.ankle_height = v[6];
  p.shoulder_width = v[7];
  p.hip_width = v[8];
  p.upper_arm_length = v[9];
  p.forearm_length = v[10];
  p.hand_length = v[11];
  p.foot_length = v[12];
  p.eye_forward = v[13];
  p.upper_trunk_share = v[14];
  p.middle_trunk_share = v[15];
  return p;
}

// The join record's presence bits.
constexpr std::uint8_t kJoinHasHeight = 1;
constexpr std::uint8_t kJoinHasAvatar = 2;

// Well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF), as the JSON
// parser admits it; the replay's hub writes the avatar into JSON, which refuses anything else.
bool valid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    if (b < 0x80) {
      ++i;
      continue;
    }
    // The lead byte gives the continuation bytes, its payload and the smallest code point that
    // needs this many bytes (below it the form is overlong).
    const std::size_t n = (b & 0xe0) == 0xc0   ? 1
                          : (b & 0xf0) == 0xe0 ? 2
                          : (b & 0xf8) == 0xf0 ? 3
                                               : 0;
    if (n == 0)
      return false;
    constexpr std::uint32_t kPayloadMask[4] = {0, 0x1f, 0x0f, 0x07};
    constexpr std::uint32_t kSmallest[4] = {0, 0x80, 0x800, 0x10000};
    std::uint32_t cp = b & kPayloadMask[n];
    const std::uint32_t min = kSmallest[n];
    if (i + n >= s.size())  // the sequence runs past the end
      return false;
    for (std::size_t k = 1; k <= n; ++k) {
      const auto c = static_cast<unsigned char>(s[i + k]);
      if ((c & 0xc0) != 0x80)
        return false;
      cp = (cp << 6) | (c & 0x3fu);
    }
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff))
      return false;
    i += n + 1;
  }
  return true;
}

// What the join codec admits as an avatar (docs/protocol.md §3, "The avatar model"): 1 to
// kMaxAvatarBytes bytes of UTF-8 without control characters (U+0000–U+001F, U+007F).
bool valid_avatar(std::string_view s) {
  if (s.empty() || s.size() > proto::kMaxAvatarBytes || !valid_utf8(s))
    return false;
  for (const char c : s) {
    const auto b = static_cast<unsigned char>(c);
    if (b < 0x20 || b == 0x7f)
      return false;
  }
  return true;
}

// What the join codec admits as a display name (docs/protocol.md §3): 1 to kMaxNameBytes bytes of
// UTF-8.
bool valid_name(std::string_view s) {
  return !s.empty() && s.size() <= proto::kMaxNameBytes && valid_utf8(s);
}

}  // namespace

std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::uint8_t b : bytes) {
    h ^= b;
    h *= 0x100000001b3ull;
  }
  return h;
}

bool RecordWriter::open(const std::string& path, std::string_view room, int tick_hz) {
  close();
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr)
    return false;
  Out o;
  o.bytes(std::string_view(kMagic, sizeof kMagic));
  o.u32(static_cast<std::uint32_t>(tick_hz));
  o.u16(static_cast<std::uint16_t>(room.size()));
  o.bytes(room);
  o.write_to(file_);
  return true;
}

void RecordWriter::join(std::uint64_t tick, std::uint16_t id, std::string_view name,
                        const proto::BodyProfile& profile,
                        const std::optional<std::string>& avatar) {
  Out o;
  head(o, RecordKind::kJoin, tick);
  o.u16(id);
  o.u16(static_cast<std::uint16_t>(name.size()));
  o.bytes(name);
  o.u8(static_cast<std::uint8_t>(profile.sex));
  o.f32(profile.mass_kg);
  o.u8(static_cast<std::uint8_t>((profile.height_m ? kJoinHasHeight : 0) |
                                 (avatar ? kJoinHasAvatar : 0)));
  o.f32(profile.height_m.value_or(0.f));
  if (avatar) {
    o.u16(static_cast<std::uint16_t>(avatar->size()));
    o.bytes(*avatar);
  }
  o.write_to(file_);
}

void RecordWriter::leave(std::uint64_t tick, std::uint16_t id) {
  Out o;
  head(o, RecordKind::kLeave, tick);
  o.u16(id);
  o.write_to(file_);
}

void RecordWriter::calibrate(std::uint64_t tick, std::uint16_t id,
                             const proto::CalibrateMessage& m) {
  Out o;
  head(o, RecordKind::kCalibrate, tick);
  o.u16(id);
  o.u8(static_cast<std::uint8_t>((m.sex ? 1 : 0) | (m.mass_kg ? 2 : 0) | (m.height_m ? 4 : 0) |
                                 (m.proportions ? 8 : 0)));
  o.u8(static_cast<std::uint8_t>(m.sex.value_or(proto::Sex::kFemale)));
  o.f32(m.mass_kg.value_or(0.f));
  o.f32(m.height_m.value_or(0.f));
  if (m.proportions) {
    for (const float v : proportion_values(*m.proportions))
      o.f32(v);
  }
  o.write_to(file_);
}

void RecordWriter::pose(std::uint64_t tick, std::uint16_t id, const proto::PoseMessage& p) {
  Out o;
  head(o, RecordKind::kPose, tick);
  o.u16(id);
  o.u32(p.seq);
  o.f64(p.client_time_s);
  o.u8(p.valid_mask);
  for (const auto& d : p.devices) {
    o.f32(d.position_ws.x);
    o.f32(d.position_ws.y);
    o.f32(d.position_ws.z);
    o.f32(d.orientation_ws.x);
    o.f32(d.orientation_ws.y);
    o.f32(d.orientation_ws.z);
    o.f32(d.orientation_ws.w);
  }
  o.write_to(file_);
}

void RecordWriter::frame(std::uint64_t tick, std::span<const std::uint8_t> bytes) {
  Out o;
  head(o, RecordKind::kFrame, tick);
  o.u32(static_cast<std::uint32_t>(bytes.size()));
  o.u64(fnv1a64(bytes));
  o.write_to(file_);
}

void RecordWriter::flush() {
  if (file_ != nullptr)
    std::fflush(file_);
}

void RecordWriter::close() {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
  }
}

RecordReader::~RecordReader() {
  if (file_ != nullptr)
    std::fclose(file_);
}

bool RecordReader::open(const std::string& path, std::string& error) {
  file_ = std::fopen(path.c_str(), "rb");
  if (file_ == nullptr) {
    error = "cannot open '" + path + "'";
    return false;
  }
  In in(file_);
  char magic[8] = {};
  in.raw(magic, sizeof magic);
  if (!in.ok() || std::memcmp(magic, kMagic, sizeof magic) != 0) {
    error = "'" + path + "' is not an embody recording";
    return false;
  }
  tick_hz_ = static_cast<int>(in.u32());
  room_ = in.str(in.u16());
  if (!in.ok() || tick_hz_ < 30 || tick_hz_ > 120 || !proto::is_identifier(room_)) {
    error = "'" + path + "' has a bad header";
    return false;
  }
  return true;
}

bool RecordReader::next(RecordEvent& e) {
  if (file_ == nullptr)
    return false;
  In in(file_);
  const std::uint8_t kind = in.u8();
  if (!in.ok())
    return false;
  e.kind = static_cast<RecordKind>(kind);
  e.tick = in.u64();
  switch (e.kind) {
    case RecordKind::kJoin: {
      e.avatar_id = in.u16();
      e.name = in.str(in.u16());
      if (!valid_name(e.name))  // damaged from here: a name the join codec refuses ends the file
        return false;
      e.profile.sex = static_cast<proto::Sex>(in.u8());
      e.profile.mass_kg = in.f32();
      const std::uint8_t bits = in.u8();
      const float h = in.f32();
      e.profile.height_m = (bits & kJoinHasHeight) ? std::optional<float>(h) : std::nullopt;
      e.avatar.reset();
      if (bits & kJoinHasAvatar) {
        std::string avatar = in.str(in.u16());
        if (valid_avatar(avatar))  // a damaged file is not trusted more than a client
          e.avatar = std::move(avatar);
      }
      break;
    }
    case RecordKind::kLeave:
      e.avatar_id = in.u16();
      break;
    case RecordKind::kCalibrate: {
      e.avatar_id = in.u16();
      const std::uint8_t bits = in.u8();
      const auto sex = static_cast<proto::Sex>(in.u8());
      const float mass = in.f32();
      const float height = in.f32();
      e.calibrate = {};
      if (bits & 1)
        e.calibrate.sex = sex;
      if (bits & 2)
        e.calibrate.mass_kg = mass;
      if (bits & 4)
        e.calibrate.height_m = height;
      if (bits & 8) {
        std::array<float, kProportionCount> values{};
        for (float& v : values)
          v = in.f32();
        proto::Proportions p = proportions_from(values);
        if (proto::valid(p))  // a damaged file is not trusted more than a client
          e.calibrate.proportions = p;
      }
      break;
    }
    case RecordKind::kPose: {
      e.avatar_id = in.u16();
      e.pose.seq = in.u32();
      e.pose.client_time_s = in.f64();
      e.pose.valid_mask = in.u8();
      for (auto& d : e.pose.devices) {
        d.position_ws.x = in.f32();
        d.position_ws.y = in.f32();
        d.position_ws.z = in.f32();
        d.orientation_ws.x = in.f32();
        d.orientation_ws.y = in.f32();
        d.orientation_ws.z = in.f32();
        d.orientation_ws.w = in.f32();
      }
      break;
    }
    case RecordKind::kFrame:
      e.frame_size = in.u32();
      e.frame_hash = in.u64();
      break;
    default:
      return false;
  }
  return in.ok();
}

ReplayResult replay_recording(const std::string& path, const std::string& frames_out,
                              bool frame_debug, const core::MotionDatabase* motion_database) {
  ReplayResult result;
  RecordReader reader;
  if (!reader.open(path, result.error))
    return result;
  std::FILE* out = nullptr;
  if (!frames_out.empty()) {
    out = std::fopen(frames_out.c_str(), "wb");
    if (out == nullptr) {
      result.error = "cannot write '" + frames_out + "'";
      return result;
    }
  }
  Metrics metrics;
  HubOptions options;
  options.tick_hz = reader.tick_hz();
  options.solve_threads = 1;
  options.max_room_size = 255;
  options.frame_debug = frame_debug;
  options.motion_database = motion_database;
  Hub hub(options, metrics);

  std::uint64_t produced_hash = 0, produced_size = 0;
  bool produced = false;
  hub.set_frame_observer([&](const std::string&, std::uint64_t, const SharedBytes& frame) {
    produced = true;
    produced_hash = fnv1a64(*frame);
    produced_size = frame->size();
    if (out != nullptr) {
      const auto n = static_cast<std::uint32_t>(frame->size());
      std::uint8_t len[4] = {static_cast<std::uint8_t>(n), static_cast<std::uint8_t>(n >> 8),
                             static_cast<std::uint8_t>(n >> 16),
                             static_cast<std::uint8_t>(n >> 24)};
      std::fwrite(len, 1, 4, out);
      std::fwrite(frame->data(), 1, frame->size(), out);
    }
  });

  std::map<std::uint16_t, std::shared_ptr<AvatarSlot>> slots;
  RecordEvent e;
  while (reader.next(e)) {
    switch (e.kind) {
      case RecordKind::kJoin:
        slots[e.avatar_id] =
            hub.join_with_id({reader.room(), e.name, e.profile, e.avatar}, e.avatar_id);
        break;
      case RecordKind::kLeave:
        if (auto it = slots.find(e.avatar_id); it != slots.end()) {
          hub.leave(it->second);
          slots.erase(it);
        }
        break;
      case RecordKind::kCalibrate:
        if (auto it = slots.find(e.avatar_id); it != slots.end())
          hub.calibrate(it->second, e.calibrate);
        break;
      case RecordKind::kPose:
        if (auto it = slots.find(e.avatar_id); it != slots.end())
          it->second->post(e.pose);
        break;
      case RecordKind::kFrame:
        produced = false;
        hub.run_tick(e.tick);
        ++result.ticks;
        if (produced)
          ++result.frames;
        if (!produced || produced_hash != e.frame_hash || produced_size != e.frame_size) {
          if (result.mismatches == 0)
            result.first_mismatch_tick = e.tick;
          ++result.mismatches;
        }
        break;
    }
  }
  if (out != nullptr)
    std::fclose(out);
  return result;
}

}  // namespace embody::server
