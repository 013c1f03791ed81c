// Join token structure (see token.h). No cryptography here: the server computes and compares the
// HMAC-SHA256 over join_token_signing_input() with OpenSSL.
#include "embody/proto/token.h"

#include <charconv>

namespace embody::proto {
namespace {

constexpr std::string_view kAlphabet =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

int sextet(char c) noexcept {
  if (c >= 'A' && c <= 'Z')
    return c - 'A';
  if (c >= 'a' && c <= 'z')
    return c - 'a' + 26;
  if (c >= '0' && c <= '9')
    return c - '0' + 52;
  if (c == '-')
    return 62;
  if (c == '_')
    return 63;
  return -1;
}

constexpr std::int64_t kMaxExpiry = 999'999'999'999;  // 12 digits

}  // namespace

bool is_identifier(std::string_view text) noexcept {
  if (text.empty() || text.size() > kMaxIdentifierBytes)
    return false;
  for (char c : text) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok)
      return false;
  }
  return true;
}

std::string base64url_encode(std::span<const std::uint8_t> bytes) {
  std::string out;
  out.reserve((bytes.size() * 4 + 2) / 3);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v =
        (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) | bytes[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest == 1) {
    const std::uint32_t v = std::uint32_t{bytes[i]} << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
  } else if (rest == 2) {
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
  }
  return out;
}

bool base64url_decode(std::string_view text, std::vector<std::uint8_t>& out) {
  if (text.size() % 4 == 1)
    return false;
  std::vector<std::uint8_t> bytes;
  bytes.reserve(text.size() * 3 / 4);
  std::uint32_t acc = 0;
  unsigned bits = 0;
  for (char c : text) {
    const int v = sextet(c);
    if (v < 0)
      return false;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes.push_back(static_cast<std::uint8_t>(acc >> bits));
      acc &= (1u << bits) - 1u;
    }
  }
  if (acc != 0)
    return false;  // non-canonical: leftover bits must be zero
  out = std::move(bytes);
  return true;
}

DecodeError parse_join_token(std::string_view text, JoinToken& out) {
  if (text.size() > kMaxTokenBytes)
    return DecodeError::kOversized;
  std::string_view parts[4];
  std::size_t start = 0;
  for (int i = 0; i < 4; ++i) {
    const std::size_t dot = text.find('.', start);
    if (i < 3) {
      if (dot == std::string_view::npos)
        return DecodeError::kBadToken;
      parts[i] = text.substr(start, dot - start);
      start = dot + 1;
    } else {
      if (dot != std::string_view::npos)
        return DecodeError::kBadToken;
      parts[i] = text.substr(start);
    }
  }
  if (!is_identifier(parts[0]) || !is_identifier(parts[1]))
    return DecodeError::kBadToken;
  const std::string_view expiry = parts[2];
  if (expiry.empty() || expiry.size() > 12 || (expiry.size() > 1 && expiry[0] == '0')) {
    return DecodeError::kBadToken;
  }
  std::int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(expiry.data(), expiry.data() + expiry.size(), value);
  if (ec != std::errc{} || ptr != expiry.data() + expiry.size() || value < 0 ||
      value > kMaxExpiry) {
    return DecodeError::kBadToken;
  }
  std::vector<std::uint8_t> mac;
  if (parts[3].size() != kTokenSignatureBase64Chars || !base64url_decode(parts[3], mac) ||
      mac.size() != kTokenSignatureBytes) {
    return DecodeError::kBadToken;
  }
  out.room = std::string(parts[0]);
  out.user = std::string(parts[1]);
  out.expiry_unix_s = value;
  out.signature_b64url = std::string(parts[3]);
  return DecodeError::kNone;
}

std::string join_token_signing_input(std::string_view room, std::string_view user,
                                     std::int64_t expiry_unix_s) {
  std::string s(kTokenSigningPrefix);
  s += room;
  s += '|';
  s += user;
  s += '|';
  s += std::to_string(expiry_unix_s);
  return s;
}

std::string format_join_token(std::string_view room, std::string_view user,
                              std::int64_t expiry_unix_s, std::span<const std::uint8_t> mac) {
  std::string s(room);
  s += '.';
  s += user;
  s += '.';
  s += std::to_string(expiry_unix_s);
  s += '.';
  s += base64url_encode(mac);
  return s;
}

}  // namespace embody::proto
