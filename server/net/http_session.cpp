#include "net/http_session.h"

#include <string>
#include <utility>

#include "embody/proto/token.h"
#include "embody/proto/wire.h"
#include "net/avatar_session.h"
#include "net/clock.h"
#include "net/echo_session.h"
#include "net/request.h"
#include "sim/log.h"

namespace embody::server {
namespace {

constexpr std::string_view kEchoPath = "/conformance/echo";

http::response<http::string_body> make_response(const http::request<http::string_body>& req,
                                                http::status status, std::string_view type,
                                                std::string body) {
  http::response<http::string_body> res{status, req.version()};
  res.set(http::field::server, "embody-server");
  res.set(http::field::content_type, type);
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  const bool head = req.method() == http::verb::head;
  res.body() = std::move(body);
  res.prepare_payload();
  if (head)
    res.body().clear();
  return res;
}

}  // namespace

template <class Stream>
HttpSession<Stream>::HttpSession(Stream&& stream, std::size_t lane, SharedState& state,
                                 std::string peer, HttpRole role,
                                 std::unique_ptr<PendingSlot> pending)
    : stream_(std::move(stream)),
      lane_(lane),
      state_(state),
      peer_(std::move(peer)),
      role_(role),
      pending_(std::move(pending)) {}

template <class Stream>
void HttpSession<Stream>::run() {
  if constexpr (kTls) {
    beast::get_lowest_layer(stream_).expires_after(
        std::chrono::seconds(state_.config().handshake_timeout_s));
    stream_.async_handshake(ssl::stream_base::server,
                            [self = this->shared_from_this()](beast::error_code ec) {
                              if (ec) {
                                self->state_.metrics().handshakes_refused.add("tls");
                                return;
                              }
                              self->do_read();
                            });
  } else {
    do_read();
  }
}

template <class Stream>
void HttpSession<Stream>::do_read() {
  parser_.emplace();
  parser_->header_limit(8 * 1024);
  parser_->body_limit(16 * 1024);
  beast::get_lowest_layer(stream_).expires_after(
      std::chrono::seconds(state_.config().handshake_timeout_s));
  http::async_read(stream_, buffer_, *parser_,
                   beast::bind_front_handler(&HttpSession::on_read, this->shared_from_this()));
}

template <class Stream>
void HttpSession<Stream>::on_read(beast::error_code ec, std::size_t) {
  if (ec == http::error::end_of_stream) {
    do_close();
    return;
  }
  if (ec)
    return;
  Request req = parser_->release();
  if (websocket::is_upgrade(req)) {
    upgrade(std::move(req));
    return;
  }
  state_.metrics().http_requests.fetch_add(1, std::memory_order_relaxed);
  respond(req);
}

template <class Stream>
void HttpSession<Stream>::refuse(const Request& req, http::status status, std::string_view reason,
                                 std::string body) {
  state_.metrics().handshakes_refused.add(reason);
  Log(LogLevel::kInfo, "ws_refused").kv("peer", peer_).kv("reason", reason);
  auto res = make_response(req, status, "text/plain; charset=utf-8", std::move(body));
  res.keep_alive(false);
  send(std::move(res));
}

template <class Stream>
void HttpSession<Stream>::upgrade(Request req) {
  const Config& config = state_.config();
  const std::string target(req.target());
  const std::string_view path = path_of(target);
  // Autobahn clients (kosoku) connect to "/": in the test profile both paths echo.
  const bool echo =
      role_ == HttpRole::kPublic && config.conformance && (path == kEchoPath || path == "/");
  if (role_ != HttpRole::kPublic || (!echo && path != proto::kEndpointPath)) {
    refuse(req, http::status::not_found, "path", "no WebSocket endpoint here\n");
    return;
  }
  if (state_.shutting_down()) {
    refuse(req, http::status::service_unavailable, "shutting_down", "shutting down\n");
    return;
  }
  if (echo) {
    beast::get_lowest_layer(stream_).expires_never();
    std::make_shared<EchoSession<Stream>>(std::move(stream_))->run(std::move(req));
    return;
  }
  if (auto it = req.find(http::field::origin); it != req.end()) {
    if (!state_.origin_allowed(std::string_view(it->value().data(), it->value().size()))) {
      refuse(req, http::status::forbidden, "origin", "origin not allowed\n");
      return;
    }
  }
  // The subprotocol names the major version (protocol.md §1): a handshake that offers none, or
  // none this server speaks, is refused rather than guessed at.
  const auto offered = req.find(http::field::sec_websocket_protocol);
  if (offered == req.end() ||
      !offers_subprotocol(std::string_view(offered->value().data(), offered->value().size()),
                          proto::kSubprotocol)) {
    refuse(req, http::status::bad_request, "subprotocol", "subprotocol embody.v1 required\n");
    return;
  }
  // ?room= names the room before the first message, for a room-affine proxy (protocol.md §1,
  // "The room in the URL"); the join on this connection must then name the same room.
  std::string room = query_param(target, proto::kRoomQueryKey);
  if (has_query_param(target, proto::kRoomQueryKey) && !proto::is_identifier(room)) {
    refuse(req, http::status::bad_request, "room", "bad ?room=: 1-64 of [A-Za-z0-9_-]\n");
    return;
  }
  std::string token = query_param(target, "token");
  if (state_.tokens().enabled() && !token.empty()) {
    const TokenStatus status = state_.tokens().verify(token, room, unix_now_s());
    if (status != TokenStatus::kOk) {
      refuse(req, http::status::unauthorized,
             std::string("token_") + std::string(to_string(status)),
             std::string("bad token: ") + std::string(to_string(status)) + "\n");
      return;
    }
  }
  if (static_cast<int>(state_.session_count()) >= config.max_connections) {
    refuse(req, http::status::service_unavailable, "server_full", "server full\n");
    return;
  }
  beast::get_lowest_layer(stream_).expires_never();
  using Ws = AvatarStream<Stream>;
  if constexpr (std::is_same_v<Ws, Socket>) {
    std::make_shared<AvatarSession<Ws>>(stream_.release_socket(), lane_, state_, std::move(token),
                                        std::move(room), peer_, std::move(pending_))
        ->run(std::move(req));
  } else {
    std::make_shared<AvatarSession<Ws>>(std::move(stream_), lane_, state_, std::move(token),
                                        std::move(room), peer_, std::move(pending_))
        ->run(std::move(req));
  }
}

template <class Stream>
void HttpSession<Stream>::respond(const Request& req) {
  if (req.method() != http::verb::get && req.method() != http::verb::head) {
    auto res = make_response(req, http::status::method_not_allowed, "text/plain", "GET or HEAD\n");
    res.set(http::field::allow, "GET, HEAD");
    send(std::move(res));
    return;
  }
  const std::string_view path = path_of(req.target());
  if (path == "/healthz") {
    send(make_response(req, http::status::ok, "text/plain; charset=utf-8", "ok\n"));
  } else if (path == "/readyz") {
    const bool ready = state_.hub().running() && !state_.shutting_down();
    send(make_response(req, ready ? http::status::ok : http::status::service_unavailable,
                       "text/plain; charset=utf-8", ready ? "ready\n" : "not ready\n"));
  } else if (path == "/metrics" && serves_metrics()) {
    send(make_response(req, http::status::ok, "text/plain; version=0.0.4; charset=utf-8",
                       state_.metrics().render_prometheus()));
  } else if (role_ == HttpRole::kMetrics || path == "/metrics") {
    if (path == "/metrics")
      state_.metrics().http_refused.add("metrics_not_public");
    send(make_response(req, http::status::not_found, "text/plain; charset=utf-8", "not found\n"));
  } else if (path == "/v1/rooms") {
    respond_rooms(req);
  } else {
    StaticFile file;
    const StaticFileStatus status = state_.files().load(path, file);
    if (status == StaticFileStatus::kOk) {
      send(make_response(req, http::status::ok, file.content_type, std::move(file.body)));
      return;
    }
    if (status != StaticFileStatus::kNotFound)
      state_.metrics().http_refused.add(to_string(status));
    if (path == "/" && !state_.files().enabled()) {
      send(make_response(
          req, http::status::ok, "text/html; charset=utf-8",
          "<!doctype html><title>embody-server</title><p>embody-server is running. "
          "No web viewer configured (--web-root). See <a href=\"/v1/rooms\">/v1/rooms</a> "
          "and <a href=\"/metrics\">/metrics</a>.</p>\n"));
    } else {
      send(make_response(req, http::status::not_found, "text/plain; charset=utf-8", "not found\n"));
    }
  }
}

// /metrics: on the --metrics-listen port when there is one, and only there; without one, on the
// public port unless join tokens are required (a server that wants tokens is public, and its
// metrics name rooms and counts that an anonymous caller has no business reading).
template <class Stream>
bool HttpSession<Stream>::serves_metrics() const {
  const Config& config = state_.config();
  if (role_ == HttpRole::kMetrics)
    return true;
  return config.metrics_listen.empty() && !state_.tokens().enabled();
}

// /v1/rooms lists display names: with join tokens required, only a caller holding a valid token
// (`Authorization: Bearer <join token>`) may see them, and only its token's room.
template <class Stream>
void HttpSession<Stream>::respond_rooms(const Request& req) {
  if (!state_.tokens().enabled()) {
    send(make_response(req, http::status::ok, "application/json", state_.hub().rooms_json()));
    return;
  }
  TokenStatus status = TokenStatus::kMissing;
  proto::JoinToken parsed;
  if (auto it = req.find(http::field::authorization); it != req.end()) {
    const std::string_view value(it->value().data(), it->value().size());
    constexpr std::string_view kBearer = "Bearer ";
    if (value.substr(0, kBearer.size()) == kBearer)
      status = state_.tokens().verify(value.substr(kBearer.size()), {}, unix_now_s(), &parsed);
  }
  if (status != TokenStatus::kOk) {
    state_.metrics().http_refused.add(std::string("rooms_token_") + std::string(to_string(status)));
    auto res = make_response(
        req, http::status::unauthorized, "text/plain; charset=utf-8",
        std::string("a join token is required: ") + std::string(to_string(status)) + "\n");
    res.set(http::field::www_authenticate, "Bearer");
    send(std::move(res));
    return;
  }
  send(make_response(req, http::status::ok, "application/json",
                     state_.hub().rooms_json(parsed.room)));
}

template <class Stream>
void HttpSession<Stream>::send(Response&& res) {
  auto sp = std::make_shared<Response>(std::move(res));
  response_ = sp;
  http::async_write(stream_, *sp,
                    [self = this->shared_from_this(), sp](beast::error_code ec, std::size_t) {
                      self->response_.reset();
                      if (ec)
                        return;
                      if (!sp->keep_alive()) {
                        self->do_close();
                        return;
                      }
                      self->do_read();
                    });
}

template <class Stream>
void HttpSession<Stream>::do_close() {
  beast::error_code ec;
  if constexpr (kTls) {
    beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(2));
    stream_.async_shutdown([self = this->shared_from_this()](beast::error_code) {
      beast::get_lowest_layer(self->stream_).close();
    });
  } else {
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  }
}

template class HttpSession<PlainStream>;
template class HttpSession<TlsStream>;

}  // namespace embody::server
