// Behaviour of the JSON control-message codec (proto/include/embody/proto/text.h).
#include "embody/proto/text.h"

#include <set>
#include <string_view>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "embody/proto/wire.h"

namespace {

using namespace embody::proto;

WelcomeMessage full_room() {
  WelcomeMessage w;
  w.avatar_id = 1;
  w.room = "big";
  w.server_time_s = 1.0;
  for (std::uint16_t i = 1; i <= kMaxAvatarsPerFrame; ++i) {
    AvatarInfo a;
    a.id = i;
    a.name = std::string(kMaxNameBytes, 'n');
    a.profile = {Sex::kMale, 123.456f, 1.987654f};
    for (auto& o : a.skeleton.rest_offsets_ls)
      o = {-0.123456f, 0.987654f, -1.234567f};
    w.avatars.push_back(a);
  }
  return w;
}

TEST(TextCodec, MeasureEqualsEncodedSize) {
  const WelcomeMessage w = full_room();
  std::string buf(measure_text(w), '\0');
  const EncodeResult r = encode_text(w, std::span<char>(buf.data(), buf.size()));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.size, buf.size());
  EXPECT_FALSE(nlohmann::json::parse(buf, nullptr, false).is_discarded());
  std::printf("[ welcome size ] full room of 64 avatars: %zu bytes (limit %zu)\n", buf.size(),
              kMaxServerMessageBytes);
  EXPECT_LE(buf.size(), kMaxServerMessageBytes);
}

TEST(TextCodec, FullRoomWelcomeRoundTrips) {
  const WelcomeMessage w = full_room();
  ServerMessage m;
  ASSERT_EQ(decode_server_text(to_text(w), m), DecodeError::kNone);
  ASSERT_TRUE(std::holds_alternative<WelcomeMessage>(m));
  EXPECT_EQ(std::get<WelcomeMessage>(m), w);
}

TEST(TextCodec, EncodeIntoASmallBufferFailsWithoutWritingPastIt) {
  ErrorMessage e{ErrorCode::kBadPose, "x"};
  std::string buf(measure_text(e) - 1, '#');
  buf.push_back('@');  // sentinel just past the span
  EXPECT_EQ(encode_text(e, std::span<char>(buf.data(), buf.size() - 1)).error,
            EncodeError::kBufferTooSmall);
  EXPECT_EQ(buf.back(), '@');
}

TEST(TextCodec, NamesWithQuotesAndControlCharactersAreEscaped) {
  JoinMessage j;
  j.room = "r";
  j.name = std::string("a\"b\\c\n\x01", 7);
  ClientMessage m;
  ASSERT_EQ(decode_client_text(to_text(j), m), DecodeError::kNone);
  EXPECT_EQ(std::get<JoinMessage>(m).name, j.name);
}

TEST(TextCodec, NonFiniteNumbersCannotBeEncoded) {
  PingMessage p{NAN};
  std::string buf(64, '\0');
  EXPECT_EQ(encode_text(p, std::span<char>(buf.data(), buf.size())).error,
            EncodeError::kInvalidValue);
}

TEST(TextCodec, NullOptionalFieldsCountAsAbsent) {
  ClientMessage m;
  ASSERT_EQ(decode_client_text(R"({"type":"join","version":1,"room":"r","name":"n","token":null,
      "profile":{"sex":"male","mass_kg":70,"height_m":null}})",
                               m),
            DecodeError::kNone);
  const auto& j = std::get<JoinMessage>(m);
  EXPECT_FALSE(j.token.has_value());
  EXPECT_FALSE(j.profile.height_m.has_value());
}

TEST(TextCodec, GarbageNeverThrows) {
  const char* samples[] = {"",
                           "{",
                           "null",
                           "\"type\"",
                           "{\"type\":null}",
                           "[[[[[[[[[[[",
                           "{\"type\":\"pose\",\"seq\":1,\"t\":1,\"hmd\":[]}",
                           "{\"type\":\"welcome\",\"avatars\":{}}"};
  for (const char* s : samples) {
    ClientMessage c;
    ServerMessage v;
    EXPECT_NE(decode_client_text(s, c), DecodeError::kNone) << s;
    EXPECT_NE(decode_server_text(s, v), DecodeError::kNone) << s;
  }
}

TEST(ErrorNames, AreStable) {
  EXPECT_EQ(to_string(DecodeError::kNonUnitQuaternion), "non_unit_quaternion");
  EXPECT_EQ(to_string(CloseCode::kBadToken), "bad_token");
  EXPECT_EQ(static_cast<int>(CloseCode::kBadOrigin), 4002);
  ErrorCode c{};
  ASSERT_TRUE(error_code_from_string("rate_limited", c));
  EXPECT_EQ(c, ErrorCode::kRateLimited);
  EXPECT_FALSE(error_code_from_string("nope", c));
}

// Every name a client can see is distinct within its table, and to_string gives the table's name
// for every value, so two errors never read the same on the wire or in a log.
template <typename Names>
void expect_distinct(const Names& names, const char* table) {
  std::set<std::string_view> seen;
  for (std::string_view name : names) {
    EXPECT_FALSE(name.empty()) << table;
    EXPECT_TRUE(seen.insert(name).second) << table << " repeats '" << name << "'";
  }
}

TEST(ErrorNames, AreDistinctAndMatchToString) {
  expect_distinct(kDecodeErrorNames, "kDecodeErrorNames");
  expect_distinct(kEncodeErrorNames, "kEncodeErrorNames");
  expect_distinct(kErrorCodeNames, "kErrorCodeNames");
  for (std::size_t i = 0; i < kDecodeErrorCount; ++i) {
    EXPECT_EQ(to_string(static_cast<DecodeError>(i)), kDecodeErrorNames[i]);
  }
  for (std::size_t i = 0; i < kErrorCodeCount; ++i) {
    const auto code = static_cast<ErrorCode>(i);
    EXPECT_EQ(to_string(code), kErrorCodeNames[i]);
    ErrorCode parsed{};
    ASSERT_TRUE(error_code_from_string(kErrorCodeNames[i], parsed)) << kErrorCodeNames[i];
    EXPECT_EQ(parsed, code);
  }
  std::set<std::string_view> close_names;
  std::set<int> close_values;
  for (const auto& [code, name] : kCloseCodeNames) {
    EXPECT_EQ(to_string(code), name);
    EXPECT_TRUE(close_names.insert(name).second) << "close name '" << name << "' repeats";
    EXPECT_TRUE(close_values.insert(static_cast<int>(code)).second)
        << "close code repeats: " << name;
  }
}

}  // namespace
