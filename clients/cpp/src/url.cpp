#include "embody/client/url.h"

#include <charconv>

namespace embody::client {

std::string Url::host_header() const {
  const bool v6 = host.find(':') != std::string::npos;
  std::string h = v6 ? "[" + host + "]" : host;
  return h + ":" + std::to_string(port);
}

std::string Url::to_string() const {
  return (tls ? "wss://" : "ws://") + host_header() + target;
}

std::optional<Url> parse_url(std::string_view text, std::string* error) {
  auto fail = [&](const char* why) -> std::optional<Url> {
    if (error != nullptr)
      *error = std::string(why) + ": '" + std::string(text) + "'";
    return std::nullopt;
  };
  for (char c : text) {
    if (static_cast<unsigned char>(c) < 0x21)
      return fail("URL contains a space or control");
  }
  Url url;
  std::string_view rest;
  if (text.starts_with("ws://")) {
    rest = text.substr(5);
    url.port = 80;
  } else if (text.starts_with("wss://")) {
    rest = text.substr(6);
    url.tls = true;
    url.port = 443;
  } else {
    return fail("URL must start with ws:// or wss://");
  }
  const std::size_t slash = rest.find_first_of("/?");
  std::string_view authority = rest.substr(0, slash);
  url.target = slash == std::string_view::npos ? "/" : std::string(rest.substr(slash));
  if (url.target.front() == '?')
    url.target.insert(0, "/");
  if (authority.find('@') != std::string_view::npos)
    return fail("URL user info is not supported");
  std::string_view port_text;
  if (authority.starts_with("[")) {
    const std::size_t close = authority.find(']');
    if (close == std::string_view::npos)
      return fail("URL has an unclosed '['");
    url.host = std::string(authority.substr(1, close - 1));
    std::string_view after = authority.substr(close + 1);
    if (!after.empty()) {
      if (after.front() != ':')
        return fail("URL has junk after ']'");
      port_text = after.substr(1);
      if (port_text.empty())
        return fail("URL has an empty port");
    }
  } else {
    const std::size_t colon = authority.rfind(':');
    url.host = std::string(authority.substr(0, colon));
    if (colon != std::string_view::npos) {
      port_text = authority.substr(colon + 1);
      if (port_text.empty())
        return fail("URL has an empty port");
    }
  }
  if (url.host.empty())
    return fail("URL has no host");
  if (!port_text.empty()) {
    unsigned value = 0;
    const auto r = std::from_chars(port_text.data(), port_text.data() + port_text.size(), value);
    if (r.ec != std::errc{} || r.ptr != port_text.data() + port_text.size() || value == 0 ||
        value > 65535) {
      return fail("URL port must be 1..65535");
    }
    url.port = static_cast<std::uint16_t>(value);
  }
  return url;
}

std::string with_query_param(std::string_view target, std::string_view key,
                             std::string_view value) {
  const std::size_t q = target.find('?');
  if (q != std::string_view::npos) {
    std::string_view query = target.substr(q + 1);
    while (!query.empty()) {
      const std::size_t amp = query.find('&');
      const std::string_view pair = query.substr(0, amp);
      if (pair.substr(0, pair.find('=')) == key)
        return std::string(target);
      if (amp == std::string_view::npos)
        break;
      query.remove_prefix(amp + 1);
    }
  }
  std::string out(target);
  if (q == std::string_view::npos)
    out += '?';
  else if (out.back() != '?' && out.back() != '&')
    out += '&';
  out.append(key).append("=").append(value);
  return out;
}

bool is_loopback_host(std::string_view host) {
  if (host == "localhost" || host == "::1")
    return true;
  if (!host.starts_with("127."))
    return false;
  int dots = 0;
  for (char c : host) {
    if (c == '.') {
      ++dots;
    } else if (c < '0' || c > '9') {
      return false;
    }
  }
  return dots == 3;
}

}  // namespace embody::client
