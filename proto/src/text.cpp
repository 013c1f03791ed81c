// JSON control messages. Decoding: nlohmann-json's no-throw parse, then typed checks that return
// DecodeError. Encoding: one serialize() per message over a writer that either counts (measure)
// or writes into the caller's buffer, so measure_text() is exact by construction. Numbers are
// written with std::to_chars (shortest round-trip form), keys in a fixed order.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

#include <nlohmann/json.hpp>

#include "embody/proto/text.h"
#include "embody/proto/token.h"

namespace embody::proto {
namespace {

using nlohmann::json;

// ---- Writer ----

class JsonWriter {
 public:
  explicit JsonWriter(std::span<char> out) noexcept : out_(out) {}

  void raw(std::string_view s) noexcept {
    for (char c : s)
      put(c);
  }
  void key(std::string_view k) noexcept {
    comma();
    quoted(k);
    put(':');
    first_ = true;  // the value that follows needs no comma
  }
  void begin_object() noexcept {
    comma();
    put('{');
    first_ = true;
  }
  void end_object() noexcept {
    put('}');
    first_ = false;
  }
  void begin_array() noexcept {
    comma();
    put('[');
    first_ = true;
  }
  void end_array() noexcept {
    put(']');
    first_ = false;
  }
  void string(std::string_view s) noexcept {
    comma_value();
    quoted(s);
  }
  void quoted(std::string_view s) noexcept {
    put('"');
    for (char ch : s) {
      const auto c = static_cast<unsigned char>(ch);
      if (c == '"') {
        raw("\\\"");
      } else if (c == '\\') {
        raw("\\\\");
      } else if (c < 0x20) {
        static constexpr char kHex[] = "0123456789abcdef";
        raw("\\u00");
        put(kHex[c >> 4]);
        put(kHex[c & 15]);
      } else {
        put(ch);
      }
    }
    put('"');
  }
  void number(double v) noexcept {
    comma_value();
    if (!std::isfinite(v)) {
      invalid_ = true;
      v = 0.0;
    }
    if (v == 0.0)
      v = 0.0;  // canonical: never "-0"
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    raw(std::string_view(buf, static_cast<std::size_t>(r.ptr - buf)));
  }
  void number(float v) noexcept {
    comma_value();
    if (!std::isfinite(v)) {
      invalid_ = true;
      v = 0.f;
    }
    if (v == 0.f)
      v = 0.f;  // canonical: never "-0"
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    raw(std::string_view(buf, static_cast<std::size_t>(r.ptr - buf)));
  }
  void integer(std::int64_t v) noexcept {
    comma_value();
    char buf[24];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    raw(std::string_view(buf, static_cast<std::size_t>(r.ptr - buf)));
  }
  void vec3(const Vec3& v) noexcept {
    begin_array();
    number(v.x), number(v.y), number(v.z);
    end_array();
  }
  void quat(const Quat& q) noexcept {
    begin_array();
    number(q.x), number(q.y), number(q.z), number(q.w);
    end_array();
  }

  std::size_t size() const noexcept { return size_; }
  EncodeResult result() const noexcept {
    if (invalid_)
      return {EncodeError::kInvalidValue, 0};
    if (size_ > out_.size())
      return {EncodeError::kBufferTooSmall, 0};
    return {EncodeError::kNone, size_};
  }

 private:
  void comma() noexcept {
    if (!first_)
      put(',');
    first_ = false;
  }
  void comma_value() noexcept { comma(); }
  void put(char c) noexcept {
    if (size_ < out_.size())
      out_[size_] = c;
    ++size_;
  }

  std::span<char> out_;
  std::size_t size_ = 0;
  bool first_ = true;
  bool invalid_ = false;
};

std::string_view sex_name(Sex s) noexcept {
  return s == Sex::kMale ? "male" : "female";
}

void write_profile(JsonWriter& w, const BodyProfile& p) {
  w.begin_object();
  w.key("sex"), w.string(sex_name(p.sex));
  w.key("mass_kg"), w.number(p.mass_kg);
  if (p.height_m)
    w.key("height_m"), w.number(*p.height_m);
  w.end_object();
}

void write_avatar(JsonWriter& w, const AvatarInfo& a) {
  w.begin_object();
  w.key("id"), w.integer(a.id);
  w.key("name"), w.string(a.name);
  w.key("profile"), write_profile(w, a.profile);
  w.key("skeleton");
  w.begin_array();
  for (std::size_t j = 0; j < kJointCount; ++j) {
    w.begin_object();
    w.key("name"), w.string(kJointNames[j]);
    w.key("parent"), w.integer(kJointParents[j]);
    w.key("offset"), w.vec3(a.skeleton.rest_offsets_ls[j]);
    w.end_object();
  }
  w.end_array();
  if (a.eyes)
    w.key("eyes"), w.vec3(*a.eyes);
  if (a.avatar)
    w.key("avatar"), w.string(*a.avatar);
  w.end_object();
}

void serialize(JsonWriter& w, const JoinMessage& m) {
  w.begin_object();
  w.key("type"), w.string("join");
  w.key("version"), w.integer(m.version);
  w.key("room"), w.string(m.room);
  w.key("name"), w.string(m.name);
  if (m.token)
    w.key("token"), w.string(*m.token);
  w.key("profile"), write_profile(w, m.profile);
  if (m.avatar)
    w.key("avatar"), w.string(*m.avatar);
  w.end_object();
}
struct ProportionField {
  const char* key;
  float Proportions::*member;
};
// In canonical (JSON) order.
constexpr ProportionField kProportionFields[] = {
    {"eye_height", &Proportions::eye_height},
    {"chin_height", &Proportions::chin_height},
    {"neck_height", &Proportions::neck_height},
    {"shoulder_height", &Proportions::shoulder_height},
    {"hip_height", &Proportions::hip_height},
    {"knee_height", &Proportions::knee_height},
    {"ankle_height", &Proportions::ankle_height},
    {"shoulder_width", &Proportions::shoulder_width},
    {"hip_width", &Proportions::hip_width},
    {"upper_arm_length", &Proportions::upper_arm_length},
    {"forearm_length", &Proportions::forearm_length},
    {"hand_length", &Proportions::hand_length},
    {"foot_length", &Proportions::foot_length},
    {"eye_forward", &Proportions::eye_forward},
    {"upper_trunk_share", &Proportions::upper_trunk_share},
    {"middle_trunk_share", &Proportions::middle_trunk_share},
};

void serialize(JsonWriter& w, const CalibrateMessage& m) {
  w.begin_object();
  w.key("type"), w.string("calibrate");
  if (m.sex)
    w.key("sex"), w.string(sex_name(*m.sex));
  if (m.mass_kg)
    w.key("mass_kg"), w.number(*m.mass_kg);
  if (m.height_m)
    w.key("height_m"), w.number(*m.height_m);
  if (m.proportions) {
    w.key("proportions");
    w.begin_object();
    for (const auto& f : kProportionFields)
      w.key(f.key), w.number((*m.proportions).*f.member);
    w.end_object();
  }
  w.end_object();
}
void serialize(JsonWriter& w, const LeaveMessage&) {
  w.begin_object();
  w.key("type"), w.string("leave");
  w.end_object();
}
void serialize(JsonWriter& w, const PoseMessage& m) {
  w.begin_object();
  w.key("type"), w.string("pose");
  w.key("seq"), w.integer(m.seq);
  w.key("t"), w.number(m.client_time_s);
  for (std::size_t i = 0; i < kDeviceCount; ++i) {
    if (!m.is_valid(static_cast<Device>(i)))
      continue;
    w.key(kDeviceNames[i]);
    w.begin_object();
    w.key("p"), w.vec3(m.devices[i].position_ws);
    w.key("q"), w.quat(m.devices[i].orientation_ws);
    w.end_object();
  }
  w.end_object();
}
void serialize(JsonWriter& w, const PingMessage& m) {
  w.begin_object();
  w.key("type"), w.string("ping");
  w.key("t"), w.number(m.client_time_s);
  w.end_object();
}
void serialize(JsonWriter& w, const WelcomeMessage& m) {
  w.begin_object();
  w.key("type"), w.string("welcome");
  w.key("version"), w.integer(kProtocolVersion);
  w.key("avatar_id"), w.integer(m.avatar_id);
  w.key("room"), w.string(m.room);
  w.key("tick_rate_hz"), w.integer(m.tick_rate_hz);
  w.key("t"), w.number(m.server_time_s);
  w.key("avatars");
  w.begin_array();
  for (const auto& a : m.avatars)
    write_avatar(w, a);
  w.end_array();
  w.end_object();
}
void serialize(JsonWriter& w, const AvatarJoinedMessage& m) {
  w.begin_object();
  w.key("type"), w.string("avatar_joined");
  w.key("avatar"), write_avatar(w, m.avatar);
  w.end_object();
}
void serialize(JsonWriter& w, const AvatarUpdatedMessage& m) {
  w.begin_object();
  w.key("type"), w.string("avatar_updated");
  w.key("avatar"), write_avatar(w, m.avatar);
  w.end_object();
}
void serialize(JsonWriter& w, const AvatarLeftMessage& m) {
  w.begin_object();
  w.key("type"), w.string("avatar_left");
  w.key("id"), w.integer(m.id);
  w.end_object();
}
void serialize(JsonWriter& w, const ErrorMessage& m) {
  w.begin_object();
  w.key("type"), w.string("error");
  w.key("code"), w.string(to_string(m.code));
  w.key("message"), w.string(m.message);
  w.end_object();
}
void serialize(JsonWriter& w, const PongMessage& m) {
  w.begin_object();
  w.key("type"), w.string("pong");
  w.key("t"), w.number(m.client_time_s);
  w.key("server_t"), w.number(m.server_time_s);
  w.end_object();
}

template <typename M>
std::size_t measure_any(const M& m) noexcept {
  JsonWriter w{std::span<char>{}};
  serialize(w, m);
  return w.size();
}
template <typename M>
EncodeResult encode_any(const M& m, std::span<char> out) noexcept {
  JsonWriter w{out};
  serialize(w, m);
  return w.result();
}

// ---- Reader helpers ----
// Each returns kNone and sets out, or the error. "Optional" getters leave out untouched when the
// key is absent or null.

const json* find(const json& obj, const char* key) noexcept {
  auto it = obj.find(key);
  if (it == obj.end())
    return nullptr;
  return &*it;
}

DecodeError get_number(const json& obj, const char* key, double& out) {
  const json* v = find(obj, key);
  if (v == nullptr)
    return DecodeError::kMissingField;
  if (!v->is_number())
    return DecodeError::kWrongFieldType;
  const double d = v->get<double>();
  if (!std::isfinite(d))
    return DecodeError::kNotFinite;
  out = d;
  return DecodeError::kNone;
}

// Absent or null: out stays empty. Otherwise a finite number within [lo, hi].
DecodeError get_optional_number(const json& obj, const char* key, double lo, double hi,
                                std::optional<float>& out) {
  const json* v = find(obj, key);
  if (v == nullptr || v->is_null())
    return DecodeError::kNone;
  double d = 0;
  if (const DecodeError e = get_number(obj, key, d); e != DecodeError::kNone)
    return e;
  if (d < lo || d > hi)
    return DecodeError::kOutOfRange;
  out = static_cast<float>(d);
  return DecodeError::kNone;
}

// Integers must be written without a fraction or exponent (JSON "1", not "1.0").
DecodeError get_uint(const json& obj, const char* key, std::uint64_t max, std::uint64_t& out) {
  const json* v = find(obj, key);
  if (v == nullptr)
    return DecodeError::kMissingField;
  if (v->is_number_unsigned()) {
    const auto u = v->get<std::uint64_t>();
    if (u > max)
      return DecodeError::kOutOfRange;
    out = u;
    return DecodeError::kNone;
  }
  if (v->is_number_integer())
    return DecodeError::kOutOfRange;  // negative
  if (v->is_number_float()) {
    return std::isfinite(v->get<double>()) ? DecodeError::kWrongFieldType : DecodeError::kNotFinite;
  }
  return DecodeError::kWrongFieldType;
}

DecodeError get_string(const json& obj, const char* key, std::string& out) {
  const json* v = find(obj, key);
  if (v == nullptr)
    return DecodeError::kMissingField;
  if (!v->is_string())
    return DecodeError::kWrongFieldType;
  out = v->get_ref<const std::string&>();
  return DecodeError::kNone;
}

DecodeError get_float_array(const json& obj, const char* key, std::size_t n, double* out) {
  const json* v = find(obj, key);
  if (v == nullptr)
    return DecodeError::kMissingField;
  if (!v->is_array())
    return DecodeError::kWrongFieldType;
  if (v->size() != n)
    return DecodeError::kOutOfRange;
  for (std::size_t i = 0; i < n; ++i) {
    const json& e = (*v)[i];
    if (!e.is_number())
      return DecodeError::kWrongFieldType;
    out[i] = e.get<double>();
    if (!std::isfinite(out[i]))
      return DecodeError::kNotFinite;
  }
  return DecodeError::kNone;
}

#define EMBODY_TRY(expr)                                         \
  do {                                                           \
    if (const DecodeError e_ = (expr); e_ != DecodeError::kNone) \
      return e_;                                                 \
  } while (0)

DecodeError parse_sex(const std::string& s, Sex& out) {
  if (s == "female") {
    out = Sex::kFemale;
  } else if (s == "male") {
    out = Sex::kMale;
  } else {
    return DecodeError::kOutOfRange;
  }
  return DecodeError::kNone;
}

DecodeError check_range(double v, double lo, double hi) {
  return (v < lo || v > hi) ? DecodeError::kOutOfRange : DecodeError::kNone;
}

bool valid_name(const std::string& s) {
  return !s.empty() && s.size() <= kMaxNameBytes;
}

// An avatar reference: 1–kMaxAvatarBytes bytes (UTF-8 already checked by the parser), no control
// characters (C0, DEL), so it can be shown or used as a URL without escaping surprises.
bool valid_avatar(const std::string& s) {
  if (s.empty() || s.size() > kMaxAvatarBytes)
    return false;
  return std::none_of(s.begin(), s.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u < 0x20 || u == 0x7F;
  });
}

// The optional "avatar" of a join or an avatar entry: absent or null leaves `out` empty.
DecodeError read_optional_avatar(const json& obj, std::optional<std::string>& out) {
  out.reset();
  const json* a = find(obj, "avatar");
  if (a == nullptr || a->is_null())
    return DecodeError::kNone;
  std::string value;
  EMBODY_TRY(get_string(obj, "avatar", value));
  if (!valid_avatar(value))
    return DecodeError::kOutOfRange;
  out = std::move(value);
  return DecodeError::kNone;
}

DecodeError read_profile(const json& obj, BodyProfile& out) {
  const json* p = find(obj, "profile");
  if (p == nullptr)
    return DecodeError::kMissingField;
  if (!p->is_object())
    return DecodeError::kWrongFieldType;
  std::string sex;
  EMBODY_TRY(get_string(*p, "sex", sex));
  EMBODY_TRY(parse_sex(sex, out.sex));
  double mass = 0;
  EMBODY_TRY(get_number(*p, "mass_kg", mass));
  EMBODY_TRY(check_range(mass, kMinMassKg, kMaxMassKg));
  out.mass_kg = static_cast<float>(mass);
  out.height_m.reset();
  return get_optional_number(*p, "height_m", kMinHeightM, kMaxHeightM, out.height_m);
}

DecodeError read_join(const json& j, JoinMessage& m) {
  std::uint64_t version = 0;
  EMBODY_TRY(get_uint(j, "version", 0xFFFFFFFFu, version));
  if (version != kProtocolVersion)
    return DecodeError::kBadVersion;
  m.version = static_cast<std::uint32_t>(version);
  EMBODY_TRY(get_string(j, "room", m.room));
  if (!is_identifier(m.room))
    return DecodeError::kOutOfRange;
  EMBODY_TRY(get_string(j, "name", m.name));
  if (!valid_name(m.name))
    return DecodeError::kOutOfRange;
  std::string token;
  const json* t = find(j, "token");
  if (t != nullptr && !t->is_null()) {
    EMBODY_TRY(get_string(j, "token", token));
    if (token.size() > kMaxTokenBytes)
      return DecodeError::kOutOfRange;
    m.token = std::move(token);
  }
  EMBODY_TRY(read_optional_avatar(j, m.avatar));
  return read_profile(j, m.profile);
}

DecodeError read_calibrate(const json& j, CalibrateMessage& m) {
  std::string sex;
  const json* s = find(j, "sex");
  if (s != nullptr && !s->is_null()) {
    EMBODY_TRY(get_string(j, "sex", sex));
    Sex value{};
    EMBODY_TRY(parse_sex(sex, value));
    m.sex = value;
  }
  EMBODY_TRY(get_optional_number(j, "mass_kg", kMinMassKg, kMaxMassKg, m.mass_kg));
  EMBODY_TRY(get_optional_number(j, "height_m", kMinHeightM, kMaxHeightM, m.height_m));
  const json* p = find(j, "proportions");
  if (p == nullptr || p->is_null())
    return DecodeError::kNone;
  if (!p->is_object())
    return DecodeError::kWrongFieldType;
  Proportions value;
  for (const auto& f : kProportionFields) {
    double v = 0;
    EMBODY_TRY(get_number(*p, f.key, v));
    EMBODY_TRY(check_range(v, 0.0, 1.0));
    value.*f.member = static_cast<float>(v);
  }
  if (!valid(value))
    return DecodeError::kOutOfRange;
  m.proportions = value;
  return DecodeError::kNone;
}

DecodeError read_vec3(const json& obj, const char* key, Vec3& out, double limit) {
  double a[3];
  EMBODY_TRY(get_float_array(obj, key, 3, a));
  for (double c : a) {
    // A value that is finite in double but overflows float is out of range too.
    if (std::fabs(c) > limit)
      return DecodeError::kOutOfRange;
  }
  out = {static_cast<float>(a[0]), static_cast<float>(a[1]), static_cast<float>(a[2])};
  return DecodeError::kNone;
}

DecodeError read_pose(const json& j, PoseMessage& m) {
  std::uint64_t seq = 0;
  EMBODY_TRY(get_uint(j, "seq", 0xFFFFFFFFu, seq));
  m.seq = static_cast<std::uint32_t>(seq);
  EMBODY_TRY(get_number(j, "t", m.client_time_s));
  if (m.client_time_s < 0.0)
    return DecodeError::kOutOfRange;
  m.valid_mask = 0;
  for (std::size_t i = 0; i < kDeviceCount; ++i) {
    const json* d = find(j, std::string(kDeviceNames[i]).c_str());
    if (d == nullptr || d->is_null())
      continue;
    if (!d->is_object())
      return DecodeError::kWrongFieldType;
    DevicePose pose;
    EMBODY_TRY(read_vec3(*d, "p", pose.position_ws, kMaxPositionAbsM));
    double q[4];
    EMBODY_TRY(get_float_array(*d, "q", 4, q));
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::fabs(norm - 1.0) > kUnitQuaternionTolerance)
      return DecodeError::kNonUnitQuaternion;
    pose.orientation_ws = {static_cast<float>(q[0]), static_cast<float>(q[1]),
                           static_cast<float>(q[2]), static_cast<float>(q[3])};
    m.devices[i] = pose;
    m.valid_mask = static_cast<std::uint8_t>(m.valid_mask | (1u << i));
  }
  return DecodeError::kNone;
}

DecodeError read_avatar(const json& a, AvatarInfo& out) {
  if (!a.is_object())
    return DecodeError::kWrongFieldType;
  std::uint64_t id = 0;
  EMBODY_TRY(get_uint(a, "id", 0xFFFF, id));
  if (id == 0)
    return DecodeError::kOutOfRange;
  out.id = static_cast<std::uint16_t>(id);
  EMBODY_TRY(get_string(a, "name", out.name));
  if (!valid_name(out.name))
    return DecodeError::kOutOfRange;
  EMBODY_TRY(read_profile(a, out.profile));
  const json* sk = find(a, "skeleton");
  if (sk == nullptr)
    return DecodeError::kMissingField;
  if (!sk->is_array())
    return DecodeError::kWrongFieldType;
  if (sk->size() != kJointCount)
    return DecodeError::kOutOfRange;
  for (std::size_t i = 0; i < kJointCount; ++i) {
    const json& bone = (*sk)[i];
    if (!bone.is_object())
      return DecodeError::kWrongFieldType;
    std::string name;
    EMBODY_TRY(get_string(bone, "name", name));
    if (name != kJointNames[i])
      return DecodeError::kOutOfRange;
    const json* parent = find(bone, "parent");
    if (parent == nullptr)
      return DecodeError::kMissingField;
    if (!parent->is_number_integer())
      return DecodeError::kWrongFieldType;
    if (parent->get<std::int64_t>() != kJointParents[i])
      return DecodeError::kOutOfRange;
    EMBODY_TRY(read_vec3(bone, "offset", out.skeleton.rest_offsets_ls[i], kMaxRestOffsetAbsM));
  }
  out.eyes.reset();
  if (find(a, "eyes") != nullptr) {
    Vec3 eyes;
    EMBODY_TRY(read_vec3(a, "eyes", eyes, kMaxRestOffsetAbsM));
    out.eyes = eyes;
  }
  return read_optional_avatar(a, out.avatar);
}

DecodeError read_avatar_field(const json& j, AvatarInfo& out) {
  const json* a = find(j, "avatar");
  if (a == nullptr)
    return DecodeError::kMissingField;
  return read_avatar(*a, out);
}

DecodeError read_welcome(const json& j, WelcomeMessage& m) {
  std::uint64_t u = 0;
  EMBODY_TRY(get_uint(j, "version", 0xFFFFFFFFu, u));
  if (u != kProtocolVersion)
    return DecodeError::kBadVersion;
  EMBODY_TRY(get_uint(j, "avatar_id", 0xFFFF, u));
  if (u == 0)
    return DecodeError::kOutOfRange;
  m.avatar_id = static_cast<std::uint16_t>(u);
  EMBODY_TRY(get_string(j, "room", m.room));
  if (!is_identifier(m.room))
    return DecodeError::kOutOfRange;
  EMBODY_TRY(get_uint(j, "tick_rate_hz", 0xFFFFFFFFu, u));
  if (u < kMinTickRateHz || u > kMaxTickRateHz)
    return DecodeError::kOutOfRange;
  m.tick_rate_hz = static_cast<std::uint32_t>(u);
  EMBODY_TRY(get_number(j, "t", m.server_time_s));
  if (m.server_time_s < 0.0)
    return DecodeError::kOutOfRange;
  const json* avatars = find(j, "avatars");
  if (avatars == nullptr)
    return DecodeError::kMissingField;
  if (!avatars->is_array())
    return DecodeError::kWrongFieldType;
  if (avatars->size() > kMaxAvatarsPerFrame)
    return DecodeError::kOutOfRange;
  m.avatars.resize(avatars->size());
  for (std::size_t i = 0; i < avatars->size(); ++i) {
    EMBODY_TRY(read_avatar((*avatars)[i], m.avatars[i]));
  }
  return DecodeError::kNone;
}

enum class Direction { kClientToServer, kServerToClient };

// Parses and classifies: kBadJson, kMissingField/kWrongFieldType for "type", kUnknownType,
// kUnexpectedType. The types of each direction are wire.h's kClientTextTypes / kServerTextTypes.
DecodeError parse_envelope(std::string_view text, std::size_t limit, Direction direction, json& doc,
                           std::string& type) {
  if (text.size() > limit)
    return DecodeError::kOversized;
  doc = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object())
    return DecodeError::kBadJson;
  EMBODY_TRY(get_string(doc, "type", type));
  const auto is = [&type](const auto& types) {
    return std::find(types.begin(), types.end(), type) != types.end();
  };
  const bool client = is(kClientTextTypes), server = is(kServerTextTypes);
  if (!client && !server)
    return DecodeError::kUnknownType;
  return client == (direction == Direction::kClientToServer) ? DecodeError::kNone
                                                             : DecodeError::kUnexpectedType;
}

}  // namespace

bool valid(const Proportions& p) {
  for (const auto& f : kProportionFields) {
    const float v = p.*f.member;
    if (!std::isfinite(v) || v < 0.f || v > 1.f)
      return false;
  }
  const bool positive = p.ankle_height > 0.f && p.shoulder_width > 0.f && p.hip_width > 0.f &&
                        p.upper_arm_length > 0.f && p.forearm_length > 0.f && p.hand_length > 0.f &&
                        p.foot_length > 0.f;
  const bool ordered = p.ankle_height < p.knee_height && p.knee_height < p.hip_height &&
                       p.hip_height < p.shoulder_height && p.shoulder_height <= p.neck_height &&
                       p.neck_height < p.chin_height && p.chin_height < p.eye_height;
  return positive && ordered && p.upper_trunk_share + p.middle_trunk_share < 1.f;
}

DecodeError decode_client_text(std::string_view text, ClientMessage& out) noexcept {
  try {
    json doc;
    std::string type;
    EMBODY_TRY(parse_envelope(text, kMaxClientMessageBytes, Direction::kClientToServer, doc, type));
    if (type == "join") {
      JoinMessage m;
      EMBODY_TRY(read_join(doc, m));
      out = std::move(m);
    } else if (type == "calibrate") {
      CalibrateMessage m;
      EMBODY_TRY(read_calibrate(doc, m));
      out = m;
    } else if (type == "leave") {
      out = LeaveMessage{};
    } else if (type == "pose") {
      PoseMessage m;
      EMBODY_TRY(read_pose(doc, m));
      out = m;
    } else {
      PingMessage m;
      EMBODY_TRY(get_number(doc, "t", m.client_time_s));
      out = m;
    }
    return DecodeError::kNone;
  } catch (...) {
    // Only std::bad_alloc can reach here (every nlohmann accessor is type-checked first).
    return DecodeError::kOversized;
  }
}

DecodeError decode_server_text(std::string_view text, ServerMessage& out) noexcept {
  try {
    json doc;
    std::string type;
    EMBODY_TRY(parse_envelope(text, kMaxServerMessageBytes, Direction::kServerToClient, doc, type));
    if (type == "welcome") {
      WelcomeMessage m;
      EMBODY_TRY(read_welcome(doc, m));
      out = std::move(m);
    } else if (type == "avatar_joined") {
      AvatarJoinedMessage m;
      EMBODY_TRY(read_avatar_field(doc, m.avatar));
      out = std::move(m);
    } else if (type == "avatar_updated") {
      AvatarUpdatedMessage m;
      EMBODY_TRY(read_avatar_field(doc, m.avatar));
      out = std::move(m);
    } else if (type == "avatar_left") {
      AvatarLeftMessage m;
      std::uint64_t id = 0;
      EMBODY_TRY(get_uint(doc, "id", 0xFFFF, id));
      if (id == 0)
        return DecodeError::kOutOfRange;
      m.id = static_cast<std::uint16_t>(id);
      out = m;
    } else if (type == "error") {
      ErrorMessage m;
      std::string code;
      EMBODY_TRY(get_string(doc, "code", code));
      if (!error_code_from_string(code, m.code))
        return DecodeError::kOutOfRange;
      EMBODY_TRY(get_string(doc, "message", m.message));
      if (m.message.size() > kMaxErrorMessageBytes)
        return DecodeError::kOutOfRange;
      out = std::move(m);
    } else {
      PongMessage m;
      EMBODY_TRY(get_number(doc, "t", m.client_time_s));
      EMBODY_TRY(get_number(doc, "server_t", m.server_time_s));
      out = m;
    }
    return DecodeError::kNone;
  } catch (...) {
    return DecodeError::kOversized;
  }
}

#define EMBODY_TEXT_CODEC(M)                                           \
  std::size_t measure_text(const M& m) noexcept {                      \
    return measure_any(m);                                             \
  }                                                                    \
  EncodeResult encode_text(const M& m, std::span<char> out) noexcept { \
    return encode_any(m, out);                                         \
  }
EMBODY_TEXT_CODEC(JoinMessage)
EMBODY_TEXT_CODEC(CalibrateMessage)
EMBODY_TEXT_CODEC(LeaveMessage)
EMBODY_TEXT_CODEC(PoseMessage)
EMBODY_TEXT_CODEC(PingMessage)
EMBODY_TEXT_CODEC(WelcomeMessage)
EMBODY_TEXT_CODEC(AvatarJoinedMessage)
EMBODY_TEXT_CODEC(AvatarUpdatedMessage)
EMBODY_TEXT_CODEC(AvatarLeftMessage)
EMBODY_TEXT_CODEC(ErrorMessage)
EMBODY_TEXT_CODEC(PongMessage)
#undef EMBODY_TEXT_CODEC

std::string frame_to_debug_text(const Frame& frame) {
  // Built with nlohmann (allocates; tools and tests only). Keys sorted by nlohmann's default map.
  json j;
  j["type"] = "frame";
  j["tick"] = frame.header.tick;
  j["t"] = frame.header.server_time_s;
  json avatars = json::array();
  for (const auto& a : frame.avatars) {
    json o;
    o["id"] = a.avatar_id;
    o["last_seq"] = a.last_seq;
    o["root"] = {a.root_position_ws.x, a.root_position_ws.y, a.root_position_ws.z};
    json rot = json::array();
    for (const auto& q : a.rotations_ls)
      rot.push_back({q.x, q.y, q.z, q.w});
    o["rotations"] = rot;
    o["feet"] = {static_cast<int>(a.feet[0]), static_cast<int>(a.feet[1])};
    if (a.step_progress)
      o["step_progress"] = {(*a.step_progress)[0], (*a.step_progress)[1]};
    if (a.debug) {
      o["com"] = {a.debug->com_ws.x, a.debug->com_ws.y, a.debug->com_ws.z};
      o["cop"] = {a.debug->cop_ws.x, a.debug->cop_ws.y, a.debug->cop_ws.z};
    }
    avatars.push_back(o);
  }
  j["avatars"] = avatars;
  return j.dump();
}

}  // namespace embody::proto
