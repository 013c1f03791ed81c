// Stable names of the protocol's error values (shared with the TypeScript and Python codecs).
#include <array>

#include "embody/proto/wire.h"

namespace embody::proto {

std::string_view to_string(DecodeError error) noexcept {
  switch (error) {
    case DecodeError::kNone:
      return "none";
    case DecodeError::kTruncated:
      return "truncated";
    case DecodeError::kOversized:
      return "oversized";
    case DecodeError::kTrailingBytes:
      return "trailing_bytes";
    case DecodeError::kBadVersion:
      return "bad_version";
    case DecodeError::kUnknownType:
      return "unknown_type";
    case DecodeError::kUnexpectedType:
      return "unexpected_type";
    case DecodeError::kNotFinite:
      return "not_finite";
    case DecodeError::kNonUnitQuaternion:
      return "non_unit_quaternion";
    case DecodeError::kOutOfRange:
      return "out_of_range";
    case DecodeError::kBadJson:
      return "bad_json";
    case DecodeError::kMissingField:
      return "missing_field";
    case DecodeError::kWrongFieldType:
      return "wrong_field_type";
    case DecodeError::kBadToken:
      return "bad_token";
  }
  return "unknown";
}

std::string_view to_string(EncodeError error) noexcept {
  switch (error) {
    case EncodeError::kNone:
      return "none";
    case EncodeError::kBufferTooSmall:
      return "buffer_too_small";
    case EncodeError::kTooManyAvatars:
      return "too_many_avatars";
    case EncodeError::kInvalidValue:
      return "invalid_value";
  }
  return "unknown";
}

namespace {
constexpr std::array<std::string_view, kErrorCodeCount> kErrorCodeNames = {
    "bad_message", "not_joined", "already_joined", "bad_pose", "rate_limited",
    "room_full",   "bad_token",  "bad_version",    "internal"};
}  // namespace

std::string_view to_string(ErrorCode code) noexcept {
  const auto i = static_cast<std::size_t>(code);
  return i < kErrorCodeNames.size() ? kErrorCodeNames[i] : std::string_view("unknown");
}

bool error_code_from_string(std::string_view text, ErrorCode& out) noexcept {
  for (std::size_t i = 0; i < kErrorCodeNames.size(); ++i) {
    if (kErrorCodeNames[i] == text) {
      out = static_cast<ErrorCode>(i);
      return true;
    }
  }
  return false;
}

std::string_view to_string(CloseCode code) noexcept {
  switch (code) {
    case CloseCode::kNormal:
      return "normal";
    case CloseCode::kGoingAway:
      return "going_away";
    case CloseCode::kPolicyViolation:
      return "policy_violation";
    case CloseCode::kMessageTooBig:
      return "message_too_big";
    case CloseCode::kInternalError:
      return "internal_error";
    case CloseCode::kProtocolError:
      return "protocol_error";
    case CloseCode::kBadToken:
      return "bad_token";
    case CloseCode::kBadOrigin:
      return "bad_origin";
    case CloseCode::kTokenExpired:
      return "token_expired";
    case CloseCode::kUnsupportedVersion:
      return "unsupported_version";
    case CloseCode::kNotJoined:
      return "not_joined";
    case CloseCode::kAlreadyJoined:
      return "already_joined";
    case CloseCode::kInvalidInput:
      return "invalid_input";
    case CloseCode::kRateLimited:
      return "rate_limited";
    case CloseCode::kSlowConsumer:
      return "slow_consumer";
    case CloseCode::kRoomFull:
      return "room_full";
    case CloseCode::kServerFull:
      return "server_full";
    case CloseCode::kServerError:
      return "server_error";
    case CloseCode::kLeft:
      return "left";
    case CloseCode::kReplaced:
      return "replaced";
    case CloseCode::kIdleTimeout:
      return "idle_timeout";
  }
  return "unknown";
}

}  // namespace embody::proto
