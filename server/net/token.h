// Join tokens (docs/protocol.md "Join tokens"; structure in embody/proto/token.h):
//   room "." user "." expiry "." base64url(HMAC-SHA256(secret, "embody-join-v1|room|user|expiry"))
// Signed and verified here with OpenSSL; comparisons are constant-time.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "embody/proto/token.h"

namespace embody::server {

enum class TokenStatus : std::uint8_t {
  kOk = 0,
  kMissing,       // no token where one is required
  kMalformed,     // does not parse (proto::parse_join_token)
  kBadSignature,  // HMAC does not match this server's secret
  kExpired,       // expiry in the past
  kRoomMismatch,  // signed for another room than the join names
};
std::string_view to_string(TokenStatus status);

class TokenVerifier {
 public:
  explicit TokenVerifier(std::string secret) : secret_(std::move(secret)) {}
  bool enabled() const { return !secret_.empty(); }
  /// Checks structure, signature and expiry; `room` empty skips the room check (handshake).
  TokenStatus verify(std::string_view token, std::string_view room, std::int64_t now_unix_s,
                     proto::JoinToken* parsed = nullptr) const;
  /// A token for `room`/`user` valid until `expiry_unix_s` (tools and tests).
  std::string sign(std::string_view room, std::string_view user, std::int64_t expiry_unix_s) const;

 private:
  std::string secret_;
};

}  // namespace embody::server
