#include "net/token.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <array>
#include <vector>

namespace embody::server {
namespace {

std::array<std::uint8_t, 32> hmac_sha256(std::string_view key, std::string_view data) {
  std::array<std::uint8_t, 32> mac{};
  unsigned int len = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()),
       reinterpret_cast<const unsigned char*>(data.data()), data.size(), mac.data(), &len);
  return mac;
}

}  // namespace

std::string_view to_string(TokenStatus status) {
  switch (status) {
    case TokenStatus::kOk:
      return "ok";
    case TokenStatus::kMissing:
      return "missing";
    case TokenStatus::kMalformed:
      return "malformed";
    case TokenStatus::kBadSignature:
      return "bad_signature";
    case TokenStatus::kExpired:
      return "expired";
    case TokenStatus::kRoomMismatch:
      return "room_mismatch";
  }
  return "unknown";
}

TokenStatus TokenVerifier::verify(std::string_view token, std::string_view room,
                                  std::int64_t now_unix_s, proto::JoinToken* parsed) const {
  if (token.empty())
    return TokenStatus::kMissing;
  proto::JoinToken t;
  if (proto::parse_join_token(token, t) != proto::DecodeError::kNone)
    return TokenStatus::kMalformed;
  std::vector<std::uint8_t> given;
  if (!proto::base64url_decode(t.signature_b64url, given) || given.size() != 32) {
    return TokenStatus::kMalformed;
  }
  const auto expected =
      hmac_sha256(secret_, proto::join_token_signing_input(t.room, t.user, t.expiry_unix_s));
  if (CRYPTO_memcmp(expected.data(), given.data(), expected.size()) != 0) {
    return TokenStatus::kBadSignature;
  }
  if (t.expiry_unix_s < now_unix_s)
    return TokenStatus::kExpired;
  if (!room.empty() && t.room != room)
    return TokenStatus::kRoomMismatch;
  if (parsed != nullptr)
    *parsed = std::move(t);
  return TokenStatus::kOk;
}

std::string TokenVerifier::sign(std::string_view room, std::string_view user,
                                std::int64_t expiry_unix_s) const {
  const auto mac = hmac_sha256(secret_, proto::join_token_signing_input(room, user, expiry_unix_s));
  return proto::format_join_token(room, user, expiry_unix_s, mac);
}

}  // namespace embody::server
