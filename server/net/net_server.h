// The network layer's facade: one port for HTTP (/healthz, /readyz, /metrics, /v1/rooms, static
// files) and WebSocket (proto::kEndpointPath, subprotocol proto::kSubprotocol), plain or TLS.
// Sessions live by shared_from_this, are pinned to one network thread each (one io_context per
// thread, no strands), keep one write in flight and a bounded outgoing queue. Only server/net
// includes Beast, and not through this header; the simulation (server/sim) never does.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "app/config.h"
#include "sim/hub.h"
#include "sim/metrics.h"

namespace embody::server {

class NetServer {
 public:
  /// Installs the network layer's frame fan-out on `hub` (Hub::set_frame_fanout): construct
  /// before hub.start(), destroy after hub.stop().
  NetServer(const Config& config, Hub& hub, Metrics& metrics);
  ~NetServer();
  NetServer(const NetServer&) = delete;
  NetServer& operator=(const NetServer&) = delete;

  /// Loads TLS material, binds and listens. Start-up: throws std::runtime_error on failure.
  void listen();
  std::uint16_t port() const;
  /// Runs the network threads until shutdown completes (SIGINT/SIGTERM or request_shutdown).
  /// On a signal: stops accepting, closes every WebSocket with 1001 within 2 s, then returns.
  void run();
  /// Same as receiving SIGTERM (thread-safe).
  void request_shutdown();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace embody::server
