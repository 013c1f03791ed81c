// JSON control messages (WebSocket text frames). Decoding parses with nlohmann-json's no-throw
// path (json::parse(text, nullptr, false)) and never throws; unknown fields are ignored, unknown
// "type"s are kUnknownType. Encoding writes canonical JSON (fixed key order, shortest round-trip
// numbers) into caller buffers; measure_text() gives the exact size. docs/protocol.md lists every
// field.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "embody/proto/messages.h"

namespace embody::proto {

// Client → server: join, calibrate, leave, pose (the JSON form of the binary pose), ping.
// kOversized above kMaxClientMessageBytes. Server-only types (welcome, ...) give kUnexpectedType.
DecodeError decode_client_text(std::string_view text, ClientMessage& out) noexcept;
// Server → client: welcome, avatar_joined, avatar_updated, avatar_left, error, pong.
// kOversized above kMaxServerMessageBytes. Client-only types give kUnexpectedType.
DecodeError decode_server_text(std::string_view text, ServerMessage& out) noexcept;

// Exact byte size of the canonical JSON of a message.
std::size_t measure_text(const JoinMessage& m) noexcept;
std::size_t measure_text(const CalibrateMessage& m) noexcept;
std::size_t measure_text(const LeaveMessage& m) noexcept;
std::size_t measure_text(const PoseMessage& m) noexcept;
std::size_t measure_text(const PingMessage& m) noexcept;
std::size_t measure_text(const WelcomeMessage& m) noexcept;
std::size_t measure_text(const AvatarJoinedMessage& m) noexcept;
std::size_t measure_text(const AvatarUpdatedMessage& m) noexcept;
std::size_t measure_text(const AvatarLeftMessage& m) noexcept;
std::size_t measure_text(const ErrorMessage& m) noexcept;
std::size_t measure_text(const PongMessage& m) noexcept;

// Writes the canonical JSON into out (not NUL-terminated). kBufferTooSmall if out is shorter than
// measure_text(m); kInvalidValue for NaN/Inf numbers (JSON has none).
EncodeResult encode_text(const JoinMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const CalibrateMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const LeaveMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const PoseMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const PingMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const WelcomeMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const AvatarJoinedMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const AvatarUpdatedMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const AvatarLeftMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const ErrorMessage& m, std::span<char> out) noexcept;
EncodeResult encode_text(const PongMessage& m, std::span<char> out) noexcept;

// Convenience for tools, tests and start-up paths (allocates): measure + encode into a string.
// Returns an empty string on an encode error.
template <typename Message>
std::string to_text(const Message& m) {
  std::string s(measure_text(m), '\0');
  const EncodeResult r = encode_text(m, std::span<char>(s.data(), s.size()));
  if (!r.ok())
    return {};
  s.resize(r.size);
  return s;
}

// A canonical JSON description of a decoded binary frame, used by the golden vectors and for
// debugging ("type":"frame"). Not a wire message.
std::string frame_to_debug_text(const Frame& frame);

}  // namespace embody::proto
