// One HTTP connection (plain or TLS): /healthz, /readyz, /metrics, /v1/rooms and static files,
// with keep-alive, an 8 KiB header and 16 KiB body bound and the handshake timeout per request.
// A WebSocket upgrade is checked here (path, shutdown, Origin, subprotocol, ?token=, connection
// limit) and handed to an AvatarSession, or in the test profile to an EchoSession, which takes
// the stream over. Lives by shared_from_this; instantiated for PlainStream and TlsStream.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "net/asio_types.h"
#include "net/shared_state.h"

namespace embody::server {

/// What a listener's HTTP sessions serve: everything (the public port), or only /metrics,
/// /healthz and /readyz (the --metrics-listen port: no WebSocket, no files, no rooms).
enum class HttpRole : std::uint8_t { kPublic = 0, kMetrics };

template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  static constexpr bool kTls = !std::is_same_v<Stream, PlainStream>;

  /// `lane`: the index of the network thread whose io_context runs the stream's executor.
  /// `pending` (public role: its slot until the join; may be null) travels on to the WebSocket
  /// session on upgrade.
  HttpSession(Stream&& stream, std::size_t lane, SharedState& state, std::string peer,
              HttpRole role = HttpRole::kPublic, std::unique_ptr<PendingSlot> pending = nullptr);

  /// Starts the TLS handshake (TLS) or the first read (on the session's thread).
  void run();

 private:
  using Request = http::request<http::string_body>;
  using Response = http::response<http::string_body>;

  void do_read();
  void on_read(beast::error_code ec, std::size_t bytes);
  void refuse(const Request& req, http::status status, std::string_view reason, std::string body);
  void upgrade(Request req);
  void respond(const Request& req);
  void respond_rooms(const Request& req);
  /// Whether this session may answer /metrics (protocol-independent access rules, operations.md).
  bool serves_metrics() const;
  void send(Response&& res);
  void do_close();

  Stream stream_;
  const std::size_t lane_;
  SharedState& state_;
  std::string peer_;
  const HttpRole role_;
  std::unique_ptr<PendingSlot> pending_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<void> response_;
};

extern template class HttpSession<PlainStream>;
extern template class HttpSession<TlsStream>;

}  // namespace embody::server
