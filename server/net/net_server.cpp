// NetServer: owns the network threads' io_contexts, the shared state, the listener, the room
// fan-out, the signals and the shutdown sequence. The pieces, in the manner of Beast's
// chat-multi example: listener -> http_session -> avatar_session / echo_session, with
// shared_state (the session registry) and room_fanout (the tick's frames) beside them.
//
// Threads: one io_context per network thread (--io-threads), each run by exactly one thread. A
// connection is pinned to one context for its life, so its handlers never run concurrently and
// need no strand. io[0] also runs the acceptor, the signals and the shutdown.
#include "net/net_server.h"

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <optional>
#include <thread>
#include <vector>

#include "embody/proto/wire.h"
#include "net/asio_types.h"
#include "net/listener.h"
#include "net/room_fanout.h"
#include "net/shared_state.h"
#include "sim/log.h"

namespace embody::server {
namespace {

std::vector<std::unique_ptr<net::io_context>> make_contexts(int n) {
  std::vector<std::unique_ptr<net::io_context>> out;
  for (int i = 0; i < std::max(1, n); ++i)
    out.push_back(std::make_unique<net::io_context>(1));  // exactly one thread runs each
  return out;
}

std::vector<net::io_context*> lanes_of(const std::vector<std::unique_ptr<net::io_context>>& io) {
  std::vector<net::io_context*> lanes;
  for (const auto& context : io)
    lanes.push_back(context.get());
  return lanes;
}

}  // namespace

struct NetServer::Impl {
  Impl(const Config& config, Hub& hub, Metrics& metrics)
      : state(config, hub, metrics),
        io(make_contexts(config.io_threads)),
        ioc(*io.front()),
        listener(lanes_of(io), state),
        fanout(lanes_of(io)) {
    for (auto& context : io)
      io_work.push_back(net::make_work_guard(context->get_executor()));
  }

  void stop_all() {
    io_work.clear();
    for (auto& context : io)
      context->stop();
  }
  void begin_shutdown(std::string_view why);
  void poll_shutdown();

  // Declared before io: sessions still queued in the io_contexts unregister themselves while they
  // are destroyed, so the registry (and the TLS context) must outlive them.
  SharedState state;
  std::optional<ssl::context> tls;
  std::vector<std::unique_ptr<net::io_context>> io;           // one per network thread
  std::vector<net::executor_work_guard<IoExecutor>> io_work;  // keeps idle threads running
  net::io_context& ioc;                                       // io[0]
  Listener listener;
  std::unique_ptr<Listener> metrics_listener;  // --metrics-listen
  net::signal_set signals{ioc, SIGINT, SIGTERM};
  net::steady_timer shutdown_timer{ioc};
  SteadyClock::time_point shutdown_began{};
  RoomFanout fanout;
};

void NetServer::Impl::begin_shutdown(std::string_view why) {
  if (!state.begin_shutting_down())
    return;
  shutdown_began = SteadyClock::now();
  Log(LogLevel::kInfo, "shutdown_begin").kv("reason", why).kv("sessions", state.session_count());
  listener.close();
  if (metrics_listener)
    metrics_listener->close();
  for (auto& s : state.live_sessions())
    s->shutdown_close();
  poll_shutdown();
}

void NetServer::Impl::poll_shutdown() {
  // Every client gets its 1001 at once; the closing handshakes have until 2 s, then we stop.
  const bool all_closed = state.session_count() == 0;
  if (all_closed || SteadyClock::now() - shutdown_began > std::chrono::milliseconds(2000)) {
    Log(LogLevel::kInfo, "shutdown_network_done").kv("sessions_left", state.session_count());
    stop_all();
    return;
  }
  shutdown_timer.expires_after(std::chrono::milliseconds(20));
  shutdown_timer.async_wait([this](beast::error_code ec) {
    if (!ec)
      poll_shutdown();
  });
}

NetServer::NetServer(const Config& config, Hub& hub, Metrics& metrics)
    : impl_(std::make_unique<Impl>(config, hub, metrics)) {
  hub.set_frame_fanout(&impl_->fanout);
}

NetServer::~NetServer() {
  impl_->state.hub().set_frame_fanout(nullptr);  // the hub is stopped by now (net_server.h)
}

void NetServer::listen() {
  Impl& s = *impl_;
  const Config& config = s.state.config();
  if (config.tls_enabled()) {
    s.tls.emplace(ssl::context::tls_server);
    s.tls->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 |
                       ssl::context::no_sslv3 | ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1 |
                       ssl::context::single_dh_use);
    s.tls->use_certificate_chain_file(config.tls_cert);
    s.tls->use_private_key_file(config.tls_key, ssl::context::pem);
  }
  const auto address =
      net::ip::make_address(config.listen == "localhost" ? "127.0.0.1" : config.listen);
  s.listener.open(tcp::endpoint(address, config.port), s.tls ? &*s.tls : nullptr);
  const std::uint16_t bound = s.listener.port();
  if (!config.port_file.empty()) {
    const std::string tmp = config.port_file + ".tmp";
    {
      std::ofstream out(tmp);
      out << bound << "\n";
    }
    std::rename(tmp.c_str(), config.port_file.c_str());
  }
  if (!config.metrics_listen.empty()) {
    const auto colon = config.metrics_listen.rfind(':');
    std::string host = config.metrics_listen.substr(0, colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']')
      host = host.substr(1, host.size() - 2);  // [::1]:9090
    const auto metrics_port =
        static_cast<std::uint16_t>(std::stoul(config.metrics_listen.substr(colon + 1)));
    s.metrics_listener = std::make_unique<Listener>(std::vector<net::io_context*>{&s.ioc}, s.state,
                                                    HttpRole::kMetrics);
    s.metrics_listener->open(
        tcp::endpoint(net::ip::make_address(host == "localhost" ? "127.0.0.1" : host),
                      metrics_port),
        nullptr);
    Log(LogLevel::kInfo, "metrics_listening")
        .kv("address", host)
        .kv("port", static_cast<unsigned>(s.metrics_listener->port()));
  }
  Log(LogLevel::kInfo, "listening")
      .kv("address", config.listen)
      .kv("port", static_cast<unsigned>(bound))
      .kv("tls", config.tls_enabled())
      .kv("tokens", s.state.tokens().enabled())
      .kv("endpoint", proto::kEndpointPath)
      .kv("conformance", config.conformance);
}

std::uint16_t NetServer::port() const {
  return impl_->listener.port();
}

void NetServer::request_shutdown() {
  net::post(impl_->ioc, [this] { impl_->begin_shutdown("requested"); });
}

void NetServer::run() {
  Impl& s = *impl_;
  s.signals.async_wait([&s](beast::error_code ec, int signo) {
    if (!ec)
      s.begin_shutdown(signo == SIGINT ? "SIGINT" : "SIGTERM");
  });
  s.listener.run();
  if (s.metrics_listener)
    s.metrics_listener->run();
  std::vector<std::thread> extra;
  for (std::size_t i = 1; i < s.io.size(); ++i)
    extra.emplace_back([&s, i] { s.io[i]->run(); });
  s.ioc.run();
  for (auto& t : extra)
    t.join();
}

}  // namespace embody::server
