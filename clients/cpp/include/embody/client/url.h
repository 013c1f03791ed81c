// WebSocket URLs: ws://host[:port]/path[?query] and wss://. Only what a client needs to connect;
// no percent-decoding (hosts and the protocol's paths and tokens are plain ASCII).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace embody::client {

struct Url {
  bool tls = false;        // wss://
  std::string host;        // name or address; IPv6 without the brackets
  std::uint16_t port = 0;  // 80 for ws://, 443 for wss:// when the URL names none
  std::string target;      // path and query, "/" when empty
  // "host:port" as the HTTP Host header wants it (brackets for IPv6).
  std::string host_header() const;
  std::string to_string() const;
};

// Parses a ws:// or wss:// URL. Returns nothing for another scheme, an empty host, a port outside
// 1..65535, or characters below 0x21 anywhere. Start-up code: `error`, when given, says why.
std::optional<Url> parse_url(std::string_view text, std::string* error = nullptr);

// True for 127.0.0.0/8, ::1 and "localhost" (the load generator's default guard).
bool is_loopback_host(std::string_view host);

}  // namespace embody::client
