// Join tokens: structure only. The server signs and verifies with HMAC-SHA256 (OpenSSL); proto has
// no crypto. Format (docs/protocol.md, "Join tokens"):
//
//   token          = room "." user "." expiry "." signature
//   room, user     = identifiers, 1–64 of [A-Za-z0-9_-]
//   expiry         = Unix time in seconds, decimal, no sign, no leading zeros, at most 12 digits
//   signature      = base64url without padding (43 chars) of
//                    HMAC-SHA256(secret, "embody-join-v1|" room "|" user "|" expiry)
//
// Every character is URL-safe, so the token can ride in the handshake's query (`?token=`).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "embody/proto/wire.h"

namespace embody::proto {

inline constexpr std::string_view kTokenSigningPrefix = "embody-join-v1|";
inline constexpr std::size_t kTokenSignatureBytes = 32;        // HMAC-SHA256
inline constexpr std::size_t kTokenSignatureBase64Chars = 43;  // unpadded base64url of 32 bytes

struct JoinToken {
  std::string room;
  std::string user;
  std::int64_t expiry_unix_s = 0;
  std::string signature_b64url;  // as in the token; base64url_decode gives the 32 MAC bytes
};

// True for 1–kMaxIdentifierBytes characters of [A-Za-z0-9_-] (rooms and user ids).
bool is_identifier(std::string_view text) noexcept;

// Structure only: four fields, identifiers valid, expiry a decimal in range, signature 43
// base64url chars that decode to 32 bytes. kBadToken otherwise; kOversized above kMaxTokenBytes.
DecodeError parse_join_token(std::string_view text, JoinToken& out);

// The exact bytes the HMAC covers: kTokenSigningPrefix + room + "|" + user + "|" + expiry.
std::string join_token_signing_input(std::string_view room, std::string_view user,
                                     std::int64_t expiry_unix_s);
// room "." user "." expiry "." base64url(mac). mac must be 32 bytes.
std::string format_join_token(std::string_view room, std::string_view user,
                              std::int64_t expiry_unix_s, std::span<const std::uint8_t> mac);

// RFC 4648 §5 base64url without padding.
std::string base64url_encode(std::span<const std::uint8_t> bytes);
// False on characters outside the alphabet, padding, an impossible length or non-zero tail bits.
bool base64url_decode(std::string_view text, std::vector<std::uint8_t>& out);

}  // namespace embody::proto
