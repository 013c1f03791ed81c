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

// `target` with `key=value` appended to its query (after "?" or "&"), unless the query already
// has `key`: the caller's URL wins. `value` is written as is (identifiers are URL-safe). The
// connection uses it to name the join's room in the upgrade (proto::kRoomQueryKey), so a
// room-affine gateway routes the socket before the first message (docs/protocol.md §1).
std::string with_query_param(std::string_view target, std::string_view key, std::string_view value);

// True for 127.0.0.0/8, ::1 and "localhost" (the load generator's default guard).
bool is_loopback_host(std::string_view host);

}  // namespace embody::client
