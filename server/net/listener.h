// Accepts TCP connections on one port and starts an HttpSession for each (TLS when a context is
// given) on the next network thread, round-robin: from then on only that thread touches the
// connection. Sets TCP_NODELAY and SO_SNDBUF (--send-buffer-bytes) per socket. The public
// listener counts every connection as pending until it joins and closes a new one at once, before
// any read, when --max-pending-per-address or --max-pending is reached (counted in
// embody_handshakes_refused_total): idle sockets cannot pile up and stall the sessions that work.
// The --metrics-listen listener (HttpRole::kMetrics) serves metrics and health only, uncapped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "net/asio_types.h"
#include "net/http_session.h"
#include "net/shared_state.h"

namespace embody::server {

class Listener {
 public:
  /// `lanes[i]` is the io_context of network thread i; lanes[0] runs the acceptor. `lanes` and
  /// `state` must outlive this.
  Listener(std::vector<net::io_context*> lanes, SharedState& state,
           HttpRole role = HttpRole::kPublic);
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  /// Binds and listens on `endpoint`; `tls` (may be null: plain) must outlive this. Start-up:
  /// throws boost::system::system_error on failure.
  void open(const tcp::endpoint& endpoint, ssl::context* tls);
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }
  /// Starts accepting (on lanes[0]'s thread, or before it runs). Stops when the server shuts down.
  void run() { do_accept(); }
  /// Stops accepting (lanes[0]'s thread).
  void close();

 private:
  void do_accept();
  void start_session(Socket socket, std::size_t lane);
  /// Public role: the new connection's pending slot, or null after closing it (a cap reached).
  std::unique_ptr<PendingSlot> admit(Socket& socket, const std::string& address);

  std::vector<net::io_context*> lanes_;
  SharedState& state_;
  const HttpRole role_;
  ssl::context* tls_ = nullptr;
  tcp::acceptor acceptor_;
  std::size_t next_lane_ = 0;  // round-robin (the accept handler, lanes[0]'s thread only)
};

}  // namespace embody::server
