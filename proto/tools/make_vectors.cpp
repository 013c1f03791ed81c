// embody-proto-vectors: writes the golden test vectors of proto/vectors/ (README.md there).
//
//   embody-proto-vectors <output-dir>
//
// Every valid message is built from plain structs and encoded with the C++ codec; every invalid
// one is a valid message with one documented defect. The program decodes each file again and
// refuses to write a vector whose decode does not give the expected result, so a committed vector
// always passes the C++ codec it was made with. Deterministic: no clock, no randomness.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "embody/proto/proto.h"

namespace {

using namespace embody::proto;
using nlohmann::json;
using Bytes = std::vector<std::uint8_t>;

std::filesystem::path g_dir;
json g_index = json::array();
int g_failures = 0;

void write_file(const std::string& file, const void* data, std::size_t size) {
  std::ofstream out(g_dir / file, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
}

// What a decoder gives for a file: {"error": name} or {"decoded": canonical JSON}, and whether
// re-encoding the decoded value reproduces the bytes exactly.
struct Outcome {
  std::string error = "none";
  json decoded;
  bool canonical = false;
};

// A text decoder's outcome: canonical when re-encoding the message gives the same text.
template <typename Message, typename Decode>
void decode_text_into(std::string_view text, Decode decode, Outcome& o) {
  Message m;
  const DecodeError e = decode(text, m);
  o.error = std::string(to_string(e));
  if (e == DecodeError::kNone) {
    const std::string again = std::visit([](const auto& v) { return to_text(v); }, m);
    o.decoded = json::parse(again);
    o.canonical = again == text;
  }
}

Outcome run_decoder(const std::string& decoder, const Bytes& bytes) {
  Outcome o;
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (decoder == "pose_binary") {
    PoseMessage p;
    const DecodeError e = decode_pose_binary(bytes, p);
    o.error = std::string(to_string(e));
    if (e == DecodeError::kNone) {
      o.decoded = json::parse(to_text(p));
      Bytes again(measure_pose_binary());
      o.canonical = encode_pose_binary(p, again).ok() && again == bytes;
    }
  } else if (decoder == "frame") {
    Frame f;
    const DecodeError e = decode_frame(bytes, f);
    o.error = std::string(to_string(e));
    if (e == DecodeError::kNone) {
      o.decoded = json::parse(frame_to_debug_text(f));
      Bytes again(measure_frame(f.avatars));
      o.canonical = encode_frame(f.header, f.avatars, again).ok() && again == bytes;
    }
  } else if (decoder == "client_text") {
    decode_text_into<ClientMessage>(
        text, [](std::string_view t, ClientMessage& m) { return decode_client_text(t, m); }, o);
  } else if (decoder == "server_text") {
    decode_text_into<ServerMessage>(
        text, [](std::string_view t, ServerMessage& m) { return decode_server_text(t, m); }, o);
  } else if (decoder == "token") {
    JoinToken t;
    const DecodeError e = parse_join_token(text, t);
    o.error = std::string(to_string(e));
    if (e == DecodeError::kNone) {
      o.decoded = {{"room", t.room},
                   {"user", t.user},
                   {"expiry", t.expiry_unix_s},
                   {"signature", t.signature_b64url},
                   {"signing_input", join_token_signing_input(t.room, t.user, t.expiry_unix_s)}};
      std::vector<std::uint8_t> mac;
      base64url_decode(t.signature_b64url, mac);
      o.canonical = format_join_token(t.room, t.user, t.expiry_unix_s, mac) == text;
    }
  }
  return o;
}

// Adds one vector. expect_error "none" means the message must decode; `note` says what it tests.
void add(const std::string& name, const std::string& decoder, const Bytes& bytes,
         const std::string& expect_error, const std::string& note, json extra = json::object()) {
  const bool binary = decoder == "pose_binary" || decoder == "frame";
  const std::string file = name + (binary ? ".bin" : ".txt");
  const Outcome o = run_decoder(decoder, bytes);
  if (o.error != expect_error) {
    std::cerr << name << ": expected " << expect_error << ", decoder gave " << o.error << "\n";
    ++g_failures;
    return;
  }
  write_file(file, bytes.data(), bytes.size());
  json entry = {{"name", name}, {"file", file}, {"decoder", decoder}, {"note", note}};
  if (expect_error == "none") {
    entry["expect"] = o.decoded;
    entry["canonical"] = o.canonical;
  } else {
    entry["error"] = expect_error;
  }
  for (auto& [k, v] : extra.items())
    entry[k] = v;
  g_index.push_back(entry);
}

Bytes text_bytes(std::string_view s) {
  return Bytes(s.begin(), s.end());
}

template <typename M>
Bytes encoded_text(const M& m) {
  return text_bytes(to_text(m));
}

// ---- Sample data ----

Quat axis_angle(double ax, double ay, double az, double angle_rad) {
  const double n = std::sqrt(ax * ax + ay * ay + az * az);
  const double s = std::sin(angle_rad / 2) / n;
  return {static_cast<float>(ax * s), static_cast<float>(ay * s), static_cast<float>(az * s),
          static_cast<float>(std::cos(angle_rad / 2))};
}

constexpr double kPi = 3.14159265358979323846;

PoseMessage sample_pose() {
  PoseMessage p;
  p.seq = 4242;
  p.client_time_s = 1234.5625;
  p.valid_mask = 0x07;
  // A user facing −Z (identity HMD), hands forward and down.
  p.devices[0] = {{0.05f, 1.62f, -0.1f}, axis_angle(1, 0, 0, -0.2)};
  p.devices[1] = {{-0.25f, 1.1f, -0.35f}, axis_angle(0, 1, 0, 0.3)};
  p.devices[2] = {{0.3f, 1.05f, -0.3f}, axis_angle(0.2f, 1, 0, -0.4)};
  return p;
}

Skeleton sample_skeleton(float scale) {
  // Rest offsets (parent space, metres) of a 1.70 m figure facing +Z, left = +X.
  const Vec3 base[kJointCount] = {
      {0, 0.95f, 0},  {0, 0.1f, 0},       {0, 0.12f, 0},       {0, 0.12f, 0},
      {0, 0.12f, 0},  {0, 0.1f, 0},       {0.04f, 0.08f, 0},   {0.12f, 0, 0},
      {0.27f, 0, 0},  {0.25f, 0, 0},      {-0.04f, 0.08f, 0},  {-0.12f, 0, 0},
      {-0.27f, 0, 0}, {-0.25f, 0, 0},     {0.09f, -0.05f, 0},  {0, -0.42f, 0},
      {0, -0.41f, 0}, {0, -0.07f, 0.13f}, {-0.09f, -0.05f, 0}, {0, -0.42f, 0},
      {0, -0.41f, 0}, {0, -0.07f, 0.13f}};
  Skeleton s;
  for (std::size_t i = 0; i < kJointCount; ++i) {
    s.rest_offsets_ls[i] = {base[i].x * scale, base[i].y * scale, base[i].z * scale};
  }
  return s;
}

AvatarInfo sample_avatar(std::uint16_t id, const char* name, Sex sex, float mass, float height) {
  AvatarInfo a;
  a.id = id;
  a.name = name;
  a.profile = {sex, mass, height};
  a.skeleton = sample_skeleton(height / 1.7f);
  return a;
}

AvatarState sample_state(std::uint16_t id, int variant) {
  AvatarState a;
  a.avatar_id = id;
  a.last_seq = 4242u + static_cast<std::uint32_t>(variant);
  a.root_position_ws = {0.05f + 0.5f * static_cast<float>(variant), 0.93f, -0.12f};
  for (std::size_t j = 0; j < kJointCount; ++j) {
    const double t = static_cast<double>(j) * 0.37 + variant;
    a.rotations_ls[j] = axis_angle(std::sin(t), 1.0 + std::cos(t * 1.3), 0.5 * std::sin(t * 0.7),
                                   0.15 + 0.1 * static_cast<double>(j % 5));
  }
  // Hips: facing −Z like the user, i.e. 180° about +Y plus a little (conventions.md).
  a.rotations_ls[0] = axis_angle(0, 1, 0, kPi - 0.05);
  if (variant == 0) {
    a.feet = {FootState::kPlanted, FootState::kStepping};
    a.step_progress = std::array<float, 2>{0.f, 0.4f};
    a.debug = BalanceDebug{{0.06f, 0.98f, -0.11f}, {0.04f, 0.f, -0.08f}};
  } else {
    a.feet = {FootState::kPlanted, FootState::kPlanted};
  }
  return a;
}

Bytes encode_pose(const PoseMessage& p) {
  Bytes b(measure_pose_binary());
  encode_pose_binary(p, b);
  return b;
}

Bytes encode(const FrameHeader& h, const std::vector<AvatarState>& avatars) {
  Bytes b(measure_frame(avatars));
  const EncodeResult r = encode_frame(h, avatars, b);
  if (!r.ok()) {
    std::cerr << "encode_frame: " << to_string(r.error) << "\n";
    std::exit(1);
  }
  return b;
}

void put_f32(Bytes& b, std::size_t at, float v) {
  std::memcpy(&b[at], &v, 4);
}

// Bit offset of joint j's 29-bit code inside avatar 0 of a frame (header 16 + 13 bytes).
constexpr std::size_t kRotationsStart = kFrameHeaderBytes + 13;
void put_rotation_code(Bytes& b, std::size_t avatar_offset, std::size_t joint, std::uint32_t code) {
  const std::size_t bit0 = (avatar_offset + 13) * 8 + joint * kRotationBits;
  for (unsigned i = 0; i < kRotationBits; ++i) {
    const std::size_t bit = bit0 + i;
    const auto mask = static_cast<std::uint8_t>(1u << (bit % 8));
    if ((code >> i) & 1u) {
      b[bit / 8] = static_cast<std::uint8_t>(b[bit / 8] | mask);
    } else {
      b[bit / 8] = static_cast<std::uint8_t>(b[bit / 8] & ~mask);
    }
  }
}

void pose_vectors() {
  const PoseMessage p = sample_pose();
  const Bytes good = encode_pose(p);
  add("pose_binary_all_devices", "pose_binary", good, "none",
      "HMD and both controllers valid; decodes to the same value as its JSON form");
  PoseMessage hmd_only = p;
  hmd_only.valid_mask = 0x01;
  add("pose_binary_hmd_only", "pose_binary", encode_pose(hmd_only), "none",
      "controllers lost: bits 1 and 2 clear, their bytes are zero and ignored");

  Bytes b = good;
  b.pop_back();
  add("pose_binary_truncated", "pose_binary", b, "truncated", "99 of 100 bytes");
  b = good;
  b.push_back(0);
  add("pose_binary_trailing", "pose_binary", b, "trailing_bytes", "101 bytes");
  b = Bytes(kMaxClientMessageBytes + 1, 0);
  std::copy(good.begin(), good.end(), b.begin());
  add("pose_binary_oversized", "pose_binary", b, "oversized", "4097 bytes, above the client limit");
  b = good;
  b[0] = 2;
  add("pose_binary_bad_version", "pose_binary", b, "bad_version", "version byte 2");
  b = good;
  b[1] = 9;
  add("pose_binary_unknown_type", "pose_binary", b, "unknown_type", "type byte 9");
  b = good;
  b[2] = 0x0F;
  add("pose_binary_reserved_bits", "pose_binary", b, "out_of_range", "valid_mask bit 3 set");
  b = good;
  b[3] = 1;
  add("pose_binary_reserved_byte", "pose_binary", b, "out_of_range", "byte 3 must be zero");
  b = good;
  put_f32(b, 16 + 4, std::nanf(""));
  add("pose_binary_nan_position", "pose_binary", b, "not_finite", "HMD y is NaN");
  b = good;
  put_f32(b, 16 + 28 + 12, INFINITY);
  add("pose_binary_inf_quaternion", "pose_binary", b, "not_finite", "left controller qx is +Inf");
  b = good;
  double inf_time = INFINITY;
  std::memcpy(&b[8], &inf_time, 8);
  add("pose_binary_inf_time", "pose_binary", b, "not_finite", "client time is +Inf");
  b = good;
  put_f32(b, 16 + 56 + 24, 0.9f);
  add("pose_binary_non_unit_quaternion", "pose_binary", b, "non_unit_quaternion",
      "right controller qw replaced by 0.9");
  b = good;
  put_f32(b, 16 + 0, 40.f);
  add("pose_binary_position_out_of_range", "pose_binary", b, "out_of_range", "HMD x = 40 m > 32 m");
  b = good;
  put_f32(b, 16 + 28 + 12, NAN);
  b[2] = 0x05;
  add("pose_binary_invalid_device_ignored", "pose_binary", b, "none",
      "left controller invalid: its NaN is not checked and decodes as zero/identity");
  FrameHeader h{7, 1.5};
  add("pose_binary_given_a_frame", "pose_binary", encode(h, {}), "unexpected_type",
      "a server frame offered to the pose decoder");
}

void frame_vectors() {
  const FrameHeader h{123456, 2057.25};
  const std::vector<AvatarState> two = {sample_state(7, 0), sample_state(9, 1)};
  const Bytes good = encode(h, two);
  add("frame_two_avatars", "frame", good, "none",
      "avatar 7 stepping with step progress and COM/COP; avatar 9 standing, base layout only",
      {{"avatar_bytes", json::array({measure_avatar(two[0]), measure_avatar(two[1])})}});
  add("frame_empty", "frame", encode(h, {}), "none", "a room with nobody in it: header only");
  std::vector<AvatarState> one = {sample_state(3, 1)};
  const Bytes single = encode(h, one);
  add("frame_one_avatar_base", "frame", single, "none",
      "one avatar without optional parts: 16 + 93 bytes");

  Bytes b = good;
  b.pop_back();
  add("frame_truncated", "frame", b, "truncated", "last byte missing");
  b = good;
  b.push_back(0);
  add("frame_trailing", "frame", b, "trailing_bytes", "one extra byte");
  b = good;
  b[0] = 0;
  add("frame_bad_version", "frame", b, "bad_version", "version byte 0");
  b = single;
  b[2] = 65;
  add("frame_too_many_avatars", "frame", b, "out_of_range", "avatar count 65 > 64");
  b = single;
  b[kFrameHeaderBytes + 6] = static_cast<std::uint8_t>((b[kFrameHeaderBytes + 6] & ~3u) | 3u);
  add("frame_bad_foot_state", "frame", b, "out_of_range", "left foot state 3");
  b = single;
  b[kFrameHeaderBytes + 6] = static_cast<std::uint8_t>(b[kFrameHeaderBytes + 6] | 0x80u);
  add("frame_reserved_flag", "frame", b, "out_of_range", "flags bit 7 set");
  b = single;
  b[kFrameHeaderBytes + 0] = 0;
  b[kFrameHeaderBytes + 1] = 0;
  add("frame_avatar_id_zero", "frame", b, "out_of_range", "avatar id 0 is reserved");
  b = single;
  put_rotation_code(b, kFrameHeaderBytes, 5, (3u << 27) | (511u << 18) | (255u << 9) | 255u);
  add("frame_rotation_code_511", "frame", b, "out_of_range",
      "joint 5 (head): a component code of 511");
  b = single;
  put_rotation_code(b, kFrameHeaderBytes, 2, (3u << 27) | (510u << 18) | (510u << 9) | 510u);
  add("frame_rotation_non_unit", "frame", b, "non_unit_quaternion",
      "joint 2 (chest): three components of 1/sqrt(2), squares sum to 1.5");
  b = single;
  const std::int16_t far = 32001;
  std::memcpy(&b[kFrameHeaderBytes + 7], &far, 2);
  add("frame_root_out_of_range", "frame", b, "out_of_range", "root x = 32.001 m");
  b = single;
  double nan_time = NAN;
  std::memcpy(&b[8], &nan_time, 8);
  add("frame_nan_time", "frame", b, "not_finite", "server time NaN");
  add("frame_given_a_pose", "frame", encode_pose(sample_pose()), "unexpected_type",
      "a client pose offered to the frame decoder");
  (void)kRotationsStart;
}

void client_text_vectors() {
  JoinMessage join;
  join.room = "lobby";
  join.name = "Ana \"the tester\"";
  join.token = "lobby.user-42.1893456000.R1nrDNIf81wKaFFcG6sGslCqzbkOYAhTUBMgr3CM1mw";
  join.profile = {Sex::kFemale, 62.5f, 1.68f};
  add("join_full", "client_text", encoded_text(join), "none",
      "every field, canonical form (a quote escaped in the name)");
  add("join_minimal", "client_text",
      text_bytes(R"({ "type": "join", "version": 1, "room": "r-1", "name": "Bo",
  "profile": { "sex": "male", "mass_kg": 80 }, "future_field": [1, 2, 3] })"),
      "none", "no token, no height, whitespace and an unknown field (ignored)");
  CalibrateMessage cal;
  cal.height_m = 1.75f;
  add("calibrate_height", "client_text", encoded_text(cal), "none", "calibrate with a height");
  add("calibrate_empty", "client_text", text_bytes(R"({"type":"calibrate"})"), "none",
      "calibrate: take the height from the HMD");
  CalibrateMessage shaped;
  shaped.proportions = Proportions{0.93f, 0.865f, 0.82f, 0.815f, 0.52f, 0.28f, 0.04f, 0.25f,
                                   0.2f,  0.19f,  0.15f, 0.11f,  0.15f, 0.05f, 0.4f,  0.35f};
  add("calibrate_with_proportions", "client_text", encoded_text(shaped), "none",
      "the proportions of the humanoid the user wears (fractions of its stature)");
  std::string text = to_text(shaped);
  auto with_field = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    return text_bytes(t);
  };
  add("calibrate_proportions_disordered", "client_text",
      with_field("\"knee_height\":0.28", "\"knee_height\":0.6"), "out_of_range",
      "knees above the hips");
  add("calibrate_proportions_above_one", "client_text",
      with_field("\"shoulder_width\":0.25", "\"shoulder_width\":1.5"), "out_of_range",
      "a width of 1.5 statures");
  add("calibrate_proportions_missing_field", "client_text", with_field("\"hand_length\":0.11,", ""),
      "missing_field", "no hand_length");
  add("calibrate_proportions_not_object", "client_text",
      text_bytes(R"({"type":"calibrate","proportions":[0.93,0.865]})"), "wrong_field_type",
      "proportions as an array");
  add("leave", "client_text", encoded_text(LeaveMessage{}), "none", "leave");
  add("ping", "client_text", encoded_text(PingMessage{12.75}), "none", "ping with client time");
  add("pose_json_all_devices", "client_text", encoded_text(sample_pose()), "none",
      "the JSON form of pose_binary_all_devices");
  PoseMessage hmd_only = sample_pose();
  hmd_only.valid_mask = 1;
  add("pose_json_hmd_only", "client_text", encoded_text(hmd_only), "none",
      "absent devices are invalid");

  const std::string profile = R"("profile":{"sex":"female","mass_kg":60})";
  auto join_with = [&](const std::string& fields) {
    return text_bytes(R"({"type":"join",)" + fields + "}");
  };
  add("join_bad_version", "client_text",
      join_with(R"("version":2,"room":"lobby","name":"A",)" + profile), "bad_version", "version 2");
  add("join_missing_room", "client_text", join_with(R"("version":1,"name":"A",)" + profile),
      "missing_field", "no room");
  add("join_bad_room", "client_text",
      join_with(R"("version":1,"room":"lob by","name":"A",)" + profile), "out_of_range",
      "room with a space");
  add("join_empty_name", "client_text",
      join_with(R"("version":1,"room":"lobby","name":"",)" + profile), "out_of_range",
      "empty display name");
  add("join_mass_is_string", "client_text",
      join_with(
          R"("version":1,"room":"lobby","name":"A","profile":{"sex":"female","mass_kg":"60"})"),
      "wrong_field_type", "mass_kg as a string");
  add("join_mass_out_of_range", "client_text",
      join_with(R"("version":1,"room":"lobby","name":"A","profile":{"sex":"female","mass_kg":5})"),
      "out_of_range", "mass 5 kg");
  add("join_bad_sex", "client_text",
      join_with(R"("version":1,"room":"lobby","name":"A","profile":{"sex":"x","mass_kg":60})"),
      "out_of_range", "sex neither female nor male");
  JoinMessage with_avatar;
  with_avatar.room = "lobby";
  with_avatar.name = "Ana";
  with_avatar.profile = {Sex::kFemale, 62.5f, std::nullopt};
  with_avatar.avatar = "https://models.example/ana.vrm";
  add("join_with_avatar", "client_text", encoded_text(with_avatar), "none",
      "the optional avatar: the model the user shows, a URL (display only)");
  const std::string join_head = R"("version":1,"room":"lobby","name":"A",)" + profile;
  add("join_avatar_too_long", "client_text",
      join_with(join_head + R"(,"avatar":")" + std::string(kMaxAvatarBytes + 1, 'a') + "\""),
      "out_of_range", "an avatar of 257 bytes");
  add("join_avatar_control_character", "client_text",
      join_with(join_head + R"(,"avatar":"mannequin\n")"), "out_of_range",
      "an avatar with a newline (control characters are refused)");
  add("join_avatar_empty", "client_text", join_with(join_head + R"(,"avatar":"")"), "out_of_range",
      "an empty avatar (absent or null means none)");
  add("join_avatar_not_string", "client_text", join_with(join_head + R"(,"avatar":{"url":"x"})"),
      "wrong_field_type", "an avatar that is an object, not a string");
  add("not_json", "client_text", text_bytes("{\"type\":\"join\""), "bad_json", "cut-off JSON");
  add("json_array", "client_text", text_bytes("[1,2]"), "bad_json", "JSON, but not an object");
  add("invalid_utf8", "client_text", text_bytes("{\"type\":\"ping\",\"t\":1,\"x\":\"\xff\"}"),
      "bad_json", "a string with an invalid UTF-8 byte");
  add("missing_type", "client_text", text_bytes(R"({"t":1})"), "missing_field", "no type");
  add("type_not_string", "client_text", text_bytes(R"({"type":3})"), "wrong_field_type",
      "type is a number");
  add("unknown_type", "client_text", text_bytes(R"({"type":"dance"})"), "unknown_type",
      "a type this version does not define");
  add("welcome_sent_to_server", "client_text", text_bytes(R"({"type":"welcome"})"),
      "unexpected_type", "a server-to-client type offered to the server decoder");
  add("pose_json_non_unit", "client_text",
      text_bytes(R"({"type":"pose","seq":1,"t":0.5,"hmd":{"p":[0,1.6,0],"q":[0,0,0,0.99]}})"),
      "non_unit_quaternion", "norm 0.99");
  add("pose_json_overflow", "client_text",
      text_bytes(R"({"type":"pose","seq":1,"t":0.5,"hmd":{"p":[1e999,1.6,0],"q":[0,0,0,1]}})"),
      "bad_json", "1e999 overflows a double: not valid JSON for any of the three codecs");
  add("pose_json_seq_fraction", "client_text", text_bytes(R"({"type":"pose","seq":1.5,"t":0.5})"),
      "wrong_field_type", "seq 1.5");
  add("pose_json_seq_negative", "client_text", text_bytes(R"({"type":"pose","seq":-1,"t":0.5})"),
      "out_of_range", "seq -1");
  add("pose_json_short_quaternion", "client_text",
      text_bytes(R"({"type":"pose","seq":1,"t":0.5,"hmd":{"p":[0,1.6,0],"q":[0,0,1]}})"),
      "out_of_range", "a quaternion of 3 numbers");
  add("pose_json_far", "client_text",
      text_bytes(R"({"type":"pose","seq":1,"t":0.5,"left":{"p":[0,1.6,-33],"q":[0,0,0,1]}})"),
      "out_of_range", "z = -33 m");
  std::string big =
      R"({"type":"ping","t":1,"pad":")" + std::string(kMaxClientMessageBytes, 'x') + "\"}";
  add("client_text_oversized", "client_text", text_bytes(big), "oversized", "above 4096 bytes");
}

void server_text_vectors() {
  WelcomeMessage w;
  w.avatar_id = 7;
  w.room = "lobby";
  w.tick_rate_hz = 60;
  w.server_time_s = 2057.25;
  w.avatars = {sample_avatar(7, "Ana", Sex::kFemale, 62.5f, 1.68f),
               sample_avatar(9, "Bo", Sex::kMale, 80.f, 1.85f)};
  add("welcome_two_avatars", "server_text", encoded_text(w), "none",
      "you (7) and one other; skeletons scaled to each user's height");
  add("avatar_joined", "server_text",
      encoded_text(AvatarJoinedMessage{sample_avatar(11, "Cy", Sex::kMale, 75.f, 1.7f)}), "none",
      "a third user joins");
  add("avatar_updated", "server_text",
      encoded_text(AvatarUpdatedMessage{sample_avatar(9, "Bo", Sex::kMale, 82.f, 1.8f)}), "none",
      "after a calibrate");
  {
    AvatarInfo with_eyes = sample_avatar(12, "Di", Sex::kFemale, 58.f, 1.62f);
    with_eyes.eyes =
        Vec3{0.f, 0.0405f, 0.0891f};  // a 1.62 m body's eyes above and ahead of the head
    add("avatar_joined_with_eyes", "server_text", encoded_text(AvatarJoinedMessage{with_eyes}),
        "none", "the optional eyes: the headset's point relative to the head joint");
    std::string far = to_text(AvatarJoinedMessage{with_eyes});
    far.replace(far.find("\"eyes\":[0,"), 10, "\"eyes\":[9,");
    add("avatar_joined_eyes_out_of_range", "server_text", text_bytes(far), "out_of_range",
        "eyes 9 m from the head joint");
    AvatarInfo shown = sample_avatar(13, "Ed", Sex::kMale, 70.f, 1.75f);
    shown.avatar = "mannequin";
    add("avatar_joined_with_avatar", "server_text", encoded_text(AvatarJoinedMessage{shown}),
        "none", "the avatar its join named, relayed: here the bundled model's name");
  }
  add("avatar_left", "server_text", encoded_text(AvatarLeftMessage{9}), "none", "9 leaves");
  add("error_bad_pose", "server_text",
      encoded_text(ErrorMessage{ErrorCode::kBadPose, "non_unit_quaternion"}), "none",
      "a non-fatal error report");
  add("pong", "server_text", encoded_text(PongMessage{12.75, 2057.5}), "none", "answer to ping");

  std::string welcome = to_text(w);
  std::string bad = welcome;
  bad.replace(bad.find("\"upperChest\""), 12, "\"upper_chest\"");
  add("welcome_bad_bone_name", "server_text", text_bytes(bad), "out_of_range", "bone 3 misnamed");
  bad = welcome;
  bad.replace(bad.find("\"tick_rate_hz\":60"), 17, "\"tick_rate_hz\":500");
  add("welcome_tick_rate_out_of_range", "server_text", text_bytes(bad), "out_of_range",
      "tick rate 500 Hz");
  bad = welcome;
  bad.replace(bad.find("\"version\":1"), 11, "\"version\":3");
  add("welcome_bad_version", "server_text", text_bytes(bad), "bad_version", "version 3");
  add("error_unknown_code", "server_text",
      text_bytes(R"({"type":"error","code":"oops","message":"?"})"), "out_of_range",
      "an error code this version does not define");
  add("join_sent_to_client", "server_text", encoded_text(LeaveMessage{}), "unexpected_type",
      "a client-to-server type offered to the client decoder");
}

void token_vectors() {
  // Signature: HMAC-SHA256 with key "embody-test-secret" over the signing input, computed once
  // with Python's hmac module (see README.md); the TS and Python tests recompute it.
  const std::string valid = "lobby.user-42.1893456000.R1nrDNIf81wKaFFcG6sGslCqzbkOYAhTUBMgr3CM1mw";
  add("token_valid", "token", text_bytes(valid), "none",
      "room lobby, user user-42, expiry 2030-01-01T00:00:00Z",
      {{"hmac_key", "embody-test-secret"},
       {"hmac_sha256_hex", "4759eb0cd21ff35c0a68515c1bab06b250aacdb90e600853501320af708cd66c"}});
  add("token_three_fields", "token", text_bytes("lobby.user-42.1893456000"), "bad_token",
      "no signature");
  add("token_bad_room", "token",
      text_bytes("lob|by.user-42.1893456000.R1nrDNIf81wKaFFcG6sGslCqzbkOYAhTUBMgr3CM1mw"),
      "bad_token", "room outside [A-Za-z0-9_-]");
  add("token_short_signature", "token", text_bytes("lobby.user-42.1893456000.R1nrDNIf81wKaFFc"),
      "bad_token", "signature of 16 characters");
  add("token_leading_zero_expiry", "token",
      text_bytes("lobby.user-42.01893456000.R1nrDNIf81wKaFFcG6sGslCqzbkOYAhTUBMgr3CM1mw"),
      "bad_token", "expiry with a leading zero");
  add("token_non_canonical_signature", "token",
      text_bytes("lobby.user-42.1893456000.R1nrDNIf81wKaFFcG6sGslCqzbkOYAhTUBMgr3CM1mx"),
      "bad_token", "last character leaves non-zero padding bits");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: embody-proto-vectors <output-dir>\n";
    return 2;
  }
  g_dir = argv[1];
  std::filesystem::create_directories(g_dir);
  pose_vectors();
  frame_vectors();
  client_text_vectors();
  server_text_vectors();
  token_vectors();
  if (g_failures != 0) {
    std::cerr << g_failures << " vector(s) did not decode as expected; nothing indexed\n";
    return 1;
  }
  const json index = {{"protocol_version", kProtocolVersion},
                      {"generator", "embody-proto-vectors (proto/tools/make_vectors.cpp)"},
                      {"vectors", g_index}};
  std::ofstream(g_dir / "index.json") << index.dump(1) << "\n";
  std::cout << "wrote " << g_index.size() << " vectors to " << g_dir << "\n";
  return 0;
}
