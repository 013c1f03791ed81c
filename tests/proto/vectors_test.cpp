// The golden vectors of proto/vectors/ (shared with the TypeScript and Python codecs): every file
// decodes to its expected value or fails with its expected error, and canonical ones re-encode to
// the same bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "embody/proto/proto.h"

namespace {

using namespace embody::proto;
using nlohmann::json;
using Bytes = std::vector<std::uint8_t>;

// EMBODY_PROTO_VECTORS_DIR in the environment overrides the compiled-in folder (used to show that
// a corrupted copy of the vectors fails).
const std::string kDir = std::getenv("EMBODY_PROTO_VECTORS_DIR") != nullptr
                             ? std::getenv("EMBODY_PROTO_VECTORS_DIR")
                             : EMBODY_PROTO_VECTORS_DIR;

json load_index() {
  std::ifstream in(kDir + "/index.json");
  return json::parse(in);
}

Bytes load_file(const std::string& name) {
  std::ifstream in(kDir + "/" + name, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Deep equality with a tolerance on numbers (float32 values written in shortest form).
bool near(const json& a, const json& b, std::string& where) {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    if (std::fabs(x - y) <= 1e-6 * std::fmax(1.0, std::fabs(y)))
      return true;
    where += ": " + a.dump() + " != " + b.dump();
    return false;
  }
  if (a.type() != b.type()) {
    where += ": " + a.dump() + " vs " + b.dump();
    return false;
  }
  if (a.is_object()) {
    if (a.size() != b.size()) {
      where += ": keys " + a.dump() + " vs " + b.dump();
      return false;
    }
    for (auto it = b.begin(); it != b.end(); ++it) {
      if (!a.contains(it.key())) {
        where += "." + it.key() + " missing";
        return false;
      }
      std::string sub = where + "." + it.key();
      if (!near(a[it.key()], it.value(), sub)) {
        where = sub;
        return false;
      }
    }
    return true;
  }
  if (a.is_array()) {
    if (a.size() != b.size()) {
      where += ": length";
      return false;
    }
    for (std::size_t i = 0; i < a.size(); ++i) {
      std::string sub = where + "[" + std::to_string(i) + "]";
      if (!near(a[i], b[i], sub)) {
        where = sub;
        return false;
      }
    }
    return true;
  }
  if (a == b)
    return true;
  where += ": " + a.dump() + " != " + b.dump();
  return false;
}

struct Result {
  std::string error;
  json decoded;
  bool reencodes = false;
};

Result decode(const std::string& decoder, const Bytes& bytes) {
  Result r;
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  DecodeError e = DecodeError::kNone;
  if (decoder == "pose_binary") {
    PoseMessage p;
    e = decode_pose_binary(bytes, p);
    if (e == DecodeError::kNone) {
      r.decoded = json::parse(to_text(p));
      Bytes again(measure_pose_binary());
      r.reencodes = encode_pose_binary(p, again).ok() && again == bytes;
    }
  } else if (decoder == "frame") {
    Frame f;
    e = decode_frame(bytes, f);
    if (e == DecodeError::kNone) {
      r.decoded = json::parse(frame_to_debug_text(f));
      Bytes again(measure_frame(f.avatars));
      r.reencodes = encode_frame(f.header, f.avatars, again).ok() && again == bytes;
    }
  } else if (decoder == "client_text") {
    ClientMessage m;
    e = decode_client_text(text, m);
    if (e == DecodeError::kNone) {
      const std::string again = std::visit([](const auto& v) { return to_text(v); }, m);
      r.decoded = json::parse(again);
      r.reencodes = again == text;
    }
  } else if (decoder == "server_text") {
    ServerMessage m;
    e = decode_server_text(text, m);
    if (e == DecodeError::kNone) {
      const std::string again = std::visit([](const auto& v) { return to_text(v); }, m);
      r.decoded = json::parse(again);
      r.reencodes = again == text;
    }
  } else if (decoder == "token") {
    JoinToken t;
    e = parse_join_token(text, t);
    if (e == DecodeError::kNone) {
      r.decoded = {{"room", t.room},
                   {"user", t.user},
                   {"expiry", t.expiry_unix_s},
                   {"signature", t.signature_b64url},
                   {"signing_input", join_token_signing_input(t.room, t.user, t.expiry_unix_s)}};
      std::vector<std::uint8_t> mac;
      r.reencodes = base64url_decode(t.signature_b64url, mac) &&
                    format_join_token(t.room, t.user, t.expiry_unix_s, mac) == text;
    }
  } else {
    ADD_FAILURE() << "unknown decoder " << decoder;
  }
  r.error = std::string(to_string(e));
  return r;
}

TEST(ProtoVectors, IndexListsEnoughValidAndInvalidVectors) {
  const json index = load_index();
  ASSERT_EQ(index["protocol_version"], kProtocolVersion);
  int valid = 0, invalid = 0;
  for (const auto& v : index["vectors"])
    (v.contains("error") ? invalid : valid)++;
  EXPECT_GE(valid, 15);
  EXPECT_GE(invalid, 40);
}

TEST(ProtoVectors, EveryVectorDecodesAsExpected) {
  const json index = load_index();
  for (const auto& v : index["vectors"]) {
    const std::string name = v["name"];
    SCOPED_TRACE(name);
    const Bytes bytes = load_file(v["file"]);
    ASSERT_FALSE(bytes.empty()) << "missing file " << v["file"];
    const Result r = decode(v["decoder"], bytes);
    if (v.contains("error")) {
      EXPECT_EQ(r.error, v["error"].get<std::string>()) << name;
    } else {
      ASSERT_EQ(r.error, "none") << name;
      std::string where = name;
      EXPECT_TRUE(near(r.decoded, v["expect"], where)) << where;
      if (v["canonical"].get<bool>()) {
        EXPECT_TRUE(r.reencodes) << name << " does not re-encode";
      }
    }
  }
}

TEST(ProtoVectors, BinaryPoseAndItsJsonFormDecodeToTheSameMessage) {
  const Bytes bin = load_file("pose_binary_all_devices.bin");
  const Bytes txt = load_file("pose_json_all_devices.txt");
  PoseMessage a;
  ClientMessage b;
  ASSERT_EQ(decode_pose_binary(bin, a), DecodeError::kNone);
  ASSERT_EQ(decode_client_text(
                std::string_view(reinterpret_cast<const char*>(txt.data()), txt.size()), b),
            DecodeError::kNone);
  ASSERT_TRUE(std::holds_alternative<PoseMessage>(b));
  EXPECT_EQ(a, std::get<PoseMessage>(b));
}

}  // namespace
