// to_string of the protocol's error values. The names themselves are wire.h's tables (generated
// from proto/spec/wire.json, shared with the TypeScript and Python codecs).
#include <algorithm>

#include "embody/proto/wire.h"

namespace embody::proto {
namespace {

template <std::size_t N>
std::string_view name_at(const std::array<std::string_view, N>& names, std::size_t i) noexcept {
  return i < N ? names[i] : std::string_view("unknown");
}

}  // namespace

std::string_view to_string(DecodeError error) noexcept {
  return name_at(kDecodeErrorNames, static_cast<std::size_t>(error));
}

std::string_view to_string(EncodeError error) noexcept {
  return name_at(kEncodeErrorNames, static_cast<std::size_t>(error));
}

std::string_view to_string(ErrorCode code) noexcept {
  return name_at(kErrorCodeNames, static_cast<std::size_t>(code));
}

bool error_code_from_string(std::string_view text, ErrorCode& out) noexcept {
  const auto* it = std::find(kErrorCodeNames.begin(), kErrorCodeNames.end(), text);
  if (it == kErrorCodeNames.end())
    return false;
  out = static_cast<ErrorCode>(it - kErrorCodeNames.begin());
  return true;
}

std::string_view to_string(CloseCode code) noexcept {
  for (const auto& [value, name] : kCloseCodeNames) {
    if (value == code)
      return name;
  }
  return "unknown";
}

}  // namespace embody::proto
