// Join token structure and base64url (proto/include/embody/proto/token.h).
#include "embody/proto/token.h"

#include <gtest/gtest.h>

namespace {

using namespace embody::proto;

TEST(Base64Url, RoundTripsEveryLengthWithoutPadding) {
  std::vector<std::uint8_t> bytes;
  for (int n = 0; n < 40; ++n) {
    const std::string text = base64url_encode(bytes);
    EXPECT_EQ(text.find('='), std::string::npos);
    std::vector<std::uint8_t> back;
    ASSERT_TRUE(base64url_decode(text, back)) << text;
    EXPECT_EQ(back, bytes);
    bytes.push_back(static_cast<std::uint8_t>(n * 37 + 250));
  }
}

TEST(Base64Url, RefusesPaddingForeignCharactersAndImpossibleLengths) {
  std::vector<std::uint8_t> out;
  EXPECT_FALSE(base64url_decode("AA==", out));
  EXPECT_FALSE(base64url_decode("A+B/", out));
  EXPECT_FALSE(base64url_decode("AAAAA", out));
  EXPECT_TRUE(base64url_decode("-_8", out));
}

TEST(JoinToken, FormatThenParseGivesTheSameFields) {
  std::vector<std::uint8_t> mac(32);
  for (std::size_t i = 0; i < mac.size(); ++i)
    mac[i] = static_cast<std::uint8_t>(i * 7);
  const std::string token = format_join_token("room_1", "alice", 1893456000, mac);
  JoinToken t;
  ASSERT_EQ(parse_join_token(token, t), DecodeError::kNone);
  EXPECT_EQ(t.room, "room_1");
  EXPECT_EQ(t.user, "alice");
  EXPECT_EQ(t.expiry_unix_s, 1893456000);
  std::vector<std::uint8_t> back;
  ASSERT_TRUE(base64url_decode(t.signature_b64url, back));
  EXPECT_EQ(back, mac);
}

TEST(JoinToken, SigningInputIsPrefixRoomUserExpiry) {
  EXPECT_EQ(join_token_signing_input("lobby", "user-42", 1893456000),
            "embody-join-v1|lobby|user-42|1893456000");
}

TEST(JoinToken, RefusesMalformedTokens) {
  JoinToken t;
  const std::string sig = "R1nrDNIf81wKaFFcG6sGslCqzbkOYAhTUBMgr3CM1mw";
  EXPECT_EQ(parse_join_token("", t), DecodeError::kBadToken);
  EXPECT_EQ(parse_join_token("a.b.1." + sig + ".x", t), DecodeError::kBadToken);
  EXPECT_EQ(parse_join_token("a.b.-1." + sig, t), DecodeError::kBadToken);
  EXPECT_EQ(parse_join_token("a.b.1234567890123." + sig, t), DecodeError::kBadToken);
  EXPECT_EQ(parse_join_token(".b.1." + sig, t), DecodeError::kBadToken);
  EXPECT_EQ(parse_join_token(std::string(600, 'a'), t), DecodeError::kOversized);
  EXPECT_EQ(parse_join_token("a.b.1." + sig, t), DecodeError::kNone);
}

TEST(Identifier, AllowsOnlyUrlSafeCharactersUpTo64) {
  EXPECT_TRUE(is_identifier("Room_1-a"));
  EXPECT_FALSE(is_identifier(""));
  EXPECT_FALSE(is_identifier("a.b"));
  EXPECT_FALSE(is_identifier("a b"));
  EXPECT_TRUE(is_identifier(std::string(64, 'x')));
  EXPECT_FALSE(is_identifier(std::string(65, 'x')));
}

}  // namespace
