#include "net/request.h"

#include <optional>

namespace embody::server {

std::string_view path_of(std::string_view target) {
  const auto q = target.find('?');
  return q == std::string_view::npos ? target : target.substr(0, q);
}

namespace {

// The first `key=value` (or bare `key`) pair of the query of `target`; nothing when absent.
std::optional<std::string_view> find_query_pair(std::string_view target, std::string_view key) {
  const auto q = target.find('?');
  if (q == std::string_view::npos)
    return std::nullopt;
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    if (pair.substr(0, pair.find('=')) == key)
      return pair;
    if (amp == std::string_view::npos)
      break;
    query.remove_prefix(amp + 1);
  }
  return std::nullopt;
}

}  // namespace

std::string query_param(std::string_view target, std::string_view key) {
  const auto pair = find_query_pair(target, key);
  if (!pair)
    return {};
  const auto eq = pair->find('=');
  return eq == std::string_view::npos ? "" : std::string(pair->substr(eq + 1));
}

bool has_query_param(std::string_view target, std::string_view key) {
  return find_query_pair(target, key).has_value();
}

bool is_loopback_origin(std::string_view origin) {
  const auto scheme = origin.find("://");
  if (scheme == std::string_view::npos)
    return false;
  std::string_view host = origin.substr(scheme + 3);
  if (host.rfind("[::1]", 0) == 0)
    return true;
  host = host.substr(0, host.find(':'));
  return host == "localhost" || host == "127.0.0.1";
}

bool offers_subprotocol(std::string_view header, std::string_view wanted) {
  while (!header.empty()) {
    const auto comma = header.find(',');
    std::string_view item = header.substr(0, comma);
    while (!item.empty() && item.front() == ' ')
      item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ')
      item.remove_suffix(1);
    if (item == wanted)
      return true;
    if (comma == std::string_view::npos)
      break;
    header.remove_prefix(comma + 1);
  }
  return false;
}

}  // namespace embody::server
