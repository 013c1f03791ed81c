#include "net/listener.h"

#include <boost/asio/post.hpp>

#include <memory>
#include <string>
#include <utility>

#include "net/http_session.h"
#include "sim/log.h"

namespace embody::server {

Listener::Listener(std::vector<net::io_context*> lanes, SharedState& state, HttpRole role)
    : lanes_(std::move(lanes)), state_(state), role_(role), acceptor_(*lanes_.front()) {}

void Listener::open(const tcp::endpoint& endpoint, ssl::context* tls) {
  tls_ = tls;
  acceptor_.open(endpoint.protocol());
  acceptor_.set_option(net::socket_base::reuse_address(true));
  acceptor_.bind(endpoint);
  acceptor_.listen(net::socket_base::max_listen_connections);
}

void Listener::close() {
  beast::error_code ignored;
  acceptor_.close(ignored);
}

void Listener::do_accept() {
  const std::size_t lane = next_lane_++ % lanes_.size();
  acceptor_.async_accept(*lanes_[lane], [this, lane](beast::error_code ec, Socket socket) {
    if (ec) {
      if (ec == net::error::operation_aborted || !acceptor_.is_open())
        return;
      Log(LogLevel::kWarn, "accept_failed").kv("error", ec.message());
    } else {
      start_session(std::move(socket), lane);
    }
    if (!state_.shutting_down())
      do_accept();
  });
}

std::unique_ptr<PendingSlot> Listener::admit(Socket& socket, const std::string& address) {
  std::string_view refused;
  auto slot = state_.admit_pending(address, refused);
  if (!slot) {
    // Refused before any read or TLS work: the cheapest answer, and the one that keeps a flood of
    // idle sockets from costing the working sessions anything but the accept.
    state_.metrics().handshakes_refused.add(refused);
    Log(LogLevel::kDebug, "ws_refused").kv("peer", address).kv("reason", refused);
    beast::error_code ignored;
    socket.set_option(net::socket_base::linger(true, 0), ignored);  // RST: no TIME_WAIT kept
    socket.close(ignored);
  }
  return slot;
}

void Listener::start_session(Socket socket, std::size_t lane) {
  beast::error_code ignored;
  const auto ep = socket.remote_endpoint(ignored);
  const std::string address = ep.address().to_string();
  std::unique_ptr<PendingSlot> pending;
  if (role_ == HttpRole::kPublic) {
    pending = admit(socket, address);
    if (!pending)
      return;
  }
  socket.set_option(tcp::no_delay(true), ignored);  // frames leave at once, no Nagle delay
  socket.set_option(net::socket_base::send_buffer_size(state_.config().send_buffer_bytes), ignored);
  std::string peer = address + ":" + std::to_string(ep.port());
  // Start the session on its own thread: from here on only that thread touches it.
  net::post(socket.get_executor(), [this, lane, peer = std::move(peer), socket = std::move(socket),
                                    pending = std::move(pending)]() mutable {
    if (tls_ != nullptr) {
      std::make_shared<HttpSession<TlsStream>>(TlsStream(PlainStream(std::move(socket)), *tls_),
                                               lane, state_, std::move(peer), role_,
                                               std::move(pending))
          ->run();
    } else {
      std::make_shared<HttpSession<PlainStream>>(PlainStream(std::move(socket)), lane, state_,
                                                 std::move(peer), role_, std::move(pending))
          ->run();
    }
  });
}

}  // namespace embody::server
