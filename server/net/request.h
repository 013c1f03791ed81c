// Small parsers for an HTTP request line and headers: the path and query parameters of a target,
// the Origin check's loopback test and the Sec-WebSocket-Protocol offer list. No Beast.
#pragma once

#include <string>
#include <string_view>

namespace embody::server {

/// `target` without its query string ("/v1/avatar?token=x" -> "/v1/avatar").
std::string_view path_of(std::string_view target);

/// Value of a query parameter, empty when absent (no percent-decoding: tokens are URL-safe by
/// construction).
std::string query_param(std::string_view target, std::string_view key);

/// True when the query of `target` has a parameter `key` (with or without a value).
bool has_query_param(std::string_view target, std::string_view key);

/// True for an Origin whose host is localhost, 127.0.0.1 or [::1], on any scheme and port.
bool is_loopback_origin(std::string_view origin);

/// True when the comma-separated Sec-WebSocket-Protocol `header` offers `wanted`.
bool offers_subprotocol(std::string_view header, std::string_view wanted);

}  // namespace embody::server
