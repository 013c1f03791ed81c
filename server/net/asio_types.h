// The Asio / Beast names every file of the network layer uses: namespace aliases, the concrete
// executor of a network thread and the stream types built on it. Included only by server/net.
#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>

namespace embody::server {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace ssl = net::ssl;
using tcp = net::ip::tcp;

/// A network thread's executor: each io_context is run by exactly one thread, so the I/O objects
/// use its concrete executor (no type-erased executor per handler).
using IoExecutor = net::io_context::executor_type;
using Socket = net::basic_stream_socket<tcp, IoExecutor>;
// HTTP (and the TLS layer) keep Beast's stream for its timeouts; a plain WebSocket runs on the
// bare socket (its own timer does the timeouts), which saves a wrapper per read and write.
using PlainStream = beast::basic_stream<tcp, IoExecutor, beast::unlimited_rate_policy>;
using TlsStream = beast::ssl_stream<PlainStream>;
using SteadyClock = std::chrono::steady_clock;

/// A steady-clock timer on the executor of `Executor` (a session's timers share its stream's).
template <class Executor>
using SteadyTimer = net::basic_waitable_timer<SteadyClock, net::wait_traits<SteadyClock>, Executor>;

}  // namespace embody::server
