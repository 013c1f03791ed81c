// The conformance echo WebSocket (--conformance only, at /conformance/echo and /): every message
// goes back as it came, text as text, binary as binary, for the Autobahn suite (scripts/autobahn).
// No limits beyond Beast's suggested server timeouts and a 64 MiB message bound.
#pragma once

#include <memory>
#include <utility>

#include "net/asio_types.h"

namespace embody::server {

template <class Stream>
class EchoSession : public std::enable_shared_from_this<EchoSession<Stream>> {
 public:
  explicit EchoSession(Stream&& stream) : ws_(std::move(stream)) {}

  /// Answers the upgrade `req`, then echoes until the peer closes or the connection fails.
  void run(http::request<http::string_body> req) {
    ws_.read_message_max(64u << 20);
    ws_.auto_fragment(false);
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    beast::get_lowest_layer(ws_).expires_never();
    ws_.async_accept(req, [self = this->shared_from_this()](beast::error_code ec) {
      if (!ec)
        self->do_read();
    });
  }

 private:
  void do_read() {
    ws_.async_read(buffer_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec)
        return;
      self->ws_.text(self->ws_.got_text());
      self->ws_.async_write(self->buffer_.data(), [self](beast::error_code e, std::size_t) {
        if (e)
          return;
        self->buffer_.consume(self->buffer_.size());
        self->do_read();
      });
    });
  }

  websocket::stream<Stream> ws_;
  beast::flat_buffer buffer_;
};

}  // namespace embody::server
