// Listener, HTTP sessions and WebSocket sessions (Beast). The Beast examples' structure
// (listener / http_session / websocket_session / shared state, shared_from_this lifetimes, one
// async_write in flight), plus what they lack: a bounded outgoing queue, read_message_max,
// handshake / idle / stall / join timeouts, Origin and token checks.
//
// Threads: one io_context per network thread (--io-threads), each run by exactly one thread. A
// connection is pinned to one context for its life, so its handlers never run concurrently and
// need no strand; the I/O objects use the context's concrete executor (no type-erased executor
// per handler). The tick hands each room's frame over with one post per network thread that has
// members of that room (RoomFanout), not one per member.
#include "net/server.h"

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <unordered_map>

#include "embody/proto/text.h"
#include "embody/proto/wire.h"
#include "net/static_files.h"
#include "net/token.h"
#include "sim/log.h"
#include "sim/pose_guard.h"

namespace embody::server {
namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace ssl = net::ssl;
using tcp = net::ip::tcp;
using IoExecutor = net::io_context::executor_type;
using Socket = net::basic_stream_socket<tcp, IoExecutor>;
// HTTP (and the TLS layer) keep Beast's stream for its timeouts; a plain WebSocket runs on the
// bare socket (its own timer does the timeouts), which saves a wrapper per read and write.
using PlainStream = beast::basic_stream<tcp, IoExecutor, beast::unlimited_rate_policy>;
using TlsStream = beast::ssl_stream<PlainStream>;
using Timer = net::basic_waitable_timer<std::chrono::steady_clock,
                                        net::wait_traits<std::chrono::steady_clock>, IoExecutor>;
using SteadyClock = std::chrono::steady_clock;

constexpr std::string_view kEchoPath = "/conformance/echo";
constexpr std::size_t kMaxQueuedControls = 64;  // control messages never dropped; beyond: slow
constexpr auto kCloseGrace = std::chrono::milliseconds(1500);

double monotonic_s() {
  return std::chrono::duration<double>(SteadyClock::now().time_since_epoch()).count();
}

std::int64_t unix_now_s() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string_view path_of(std::string_view target) {
  const auto q = target.find('?');
  return q == std::string_view::npos ? target : target.substr(0, q);
}

/// Value of a query parameter (no percent-decoding: tokens are URL-safe by construction).
std::string query_param(std::string_view target, std::string_view key) {
  const auto q = target.find('?');
  if (q == std::string_view::npos)
    return {};
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const auto eq = pair.find('=');
    if (pair.substr(0, eq) == key)
      return eq == std::string_view::npos ? "" : std::string(pair.substr(eq + 1));
    if (amp == std::string_view::npos)
      break;
    query.remove_prefix(amp + 1);
  }
  return {};
}

bool is_loopback_origin(std::string_view origin) {
  const auto scheme = origin.find("://");
  if (scheme == std::string_view::npos)
    return false;
  std::string_view host = origin.substr(scheme + 3);
  if (host.rfind("[::1]", 0) == 0)
    return true;
  host = host.substr(0, host.find(':'));
  return host == "localhost" || host == "127.0.0.1";
}

bool offers_subprotocol(std::string_view header, std::string_view wanted) {
  while (!header.empty()) {
    const auto comma = header.find(',');
    std::string_view item = header.substr(0, comma);
    while (!item.empty() && item.front() == ' ')
      item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ')
      item.remove_suffix(1);
    if (item == wanted)
      return true;
    if (comma == std::string_view::npos)
      break;
    header.remove_prefix(comma + 1);
  }
  return false;
}

class SessionBase {
 public:
  virtual ~SessionBase() = default;
  virtual void shutdown_close() = 0;  // any thread: close with 1001
  virtual void replaced_close() = 0;  // any thread: close with 4901 (the user joined elsewhere)
};

/// What the room fan-out needs of a member: which network thread owns it, and a way to queue a
/// frame when already running there.
class NetMember : public MemberSink {
 public:
  explicit NetMember(std::size_t io_index) : io_index_(io_index) {}
  std::size_t io_index() const { return io_index_; }
  /// On the member's own network thread only.
  virtual void queue_frame_here(const SharedBytes& frame) = 0;

 private:
  const std::size_t io_index_;
};

/// The WebSocket of an avatar session: the bare socket for plain connections, TLS over Beast's
/// stream otherwise.
template <class HttpStream>
using AvatarStream =
    std::conditional_t<std::is_same_v<HttpStream, PlainStream>, Socket, HttpStream>;

template <class Ws>
Socket& socket_of(Ws& ws) {
  auto& lowest = beast::get_lowest_layer(ws);
  if constexpr (std::is_same_v<std::decay_t<decltype(lowest)>, Socket>) {
    return lowest;
  } else {
    return lowest.socket();
  }
}

std::vector<std::unique_ptr<net::io_context>> make_contexts(int n) {
  std::vector<std::unique_ptr<net::io_context>> out;
  for (int i = 0; i < std::max(1, n); ++i)
    out.push_back(std::make_unique<net::io_context>(1));  // exactly one thread runs each
  return out;
}

}  // namespace

struct NetServer::Impl {
  const Config& config;
  Hub& hub;
  Metrics& metrics;
  TokenVerifier tokens;
  StaticFiles files;
  // Declared before ioc: sessions still queued in the io_context unregister themselves while it is
  // destroyed, so the registry (and the TLS context) must outlive it.
  std::mutex sessions_mutex;
  std::unordered_map<std::uint64_t, std::weak_ptr<SessionBase>> sessions;
  std::unordered_map<std::string, std::uint64_t> users;  // token user -> the session holding it
  std::uint64_t next_session_id = 1;
  std::atomic<bool> shutting_down{false};
  SteadyClock::time_point shutdown_began{};
  std::optional<ssl::context> tls;
  // One context per network thread; io[0] also runs the acceptor, the signals and the shutdown.
  std::vector<std::unique_ptr<net::io_context>> io;
  std::vector<net::executor_work_guard<IoExecutor>> io_work;  // keeps idle threads running
  net::io_context& ioc;
  std::size_t next_io = 0;  // round-robin for new connections (accept handler, io[0] only)
  tcp::acceptor acceptor{ioc};
  net::signal_set signals{ioc, SIGINT, SIGTERM};
  net::steady_timer shutdown_timer{ioc};

  // The hub's frame hand-off: one post per (room, network thread with members of the room); the
  // handler queues the frame on each of that thread's members in room order.
  struct RoomFanout final : FrameFanout {
    explicit RoomFanout(Impl& i) : impl(i) {}
    void deliver(std::shared_ptr<const RoomFrame> room) override;
    Impl& impl;
  } fanout{*this};

  Impl(const Config& c, Hub& h, Metrics& m)
      : config(c),
        hub(h),
        metrics(m),
        tokens(c.token_secret),
        files(c.web_root),
        io(make_contexts(c.io_threads)),
        ioc(*io.front()) {
    for (auto& context : io)
      io_work.push_back(net::make_work_guard(context->get_executor()));
  }

  void stop_all() {
    io_work.clear();
    for (auto& context : io)
      context->stop();
  }

  std::uint64_t add_session(std::weak_ptr<SessionBase> s) {
    std::lock_guard lock(sessions_mutex);
    const std::uint64_t id = next_session_id++;
    sessions.emplace(id, std::move(s));
    return id;
  }
  void remove_session(std::uint64_t id) {
    std::lock_guard lock(sessions_mutex);
    sessions.erase(id);
  }
  // One connection per token user (protocol.md §9): the session now joined as `user` takes the
  // user over; the one that had it (if still open) is returned, to be closed with 4901.
  std::shared_ptr<SessionBase> take_user(const std::string& user, std::uint64_t session_id) {
    std::lock_guard lock(sessions_mutex);
    auto [it, inserted] = users.try_emplace(user, session_id);
    if (inserted || it->second == session_id)
      return nullptr;
    const std::uint64_t previous = it->second;
    it->second = session_id;
    const auto s = sessions.find(previous);
    return s == sessions.end() ? nullptr : s->second.lock();
  }
  void release_user(const std::string& user, std::uint64_t session_id) {
    std::lock_guard lock(sessions_mutex);
    const auto it = users.find(user);
    if (it != users.end() && it->second == session_id)
      users.erase(it);
  }
  std::size_t session_count() {
    std::lock_guard lock(sessions_mutex);
    return sessions.size();
  }

  void do_accept();
  void begin_shutdown(std::string_view why);
  void poll_shutdown();
  bool origin_allowed(std::string_view origin) const {
    if (config.allowed_origins.empty())
      return is_loopback_origin(origin);
    for (const auto& o : config.allowed_origins) {
      if (o == origin || o == "*")
        return true;
    }
    return false;
  }
};

namespace {

using Impl = NetServer::Impl;

// ---- WebSocket: the avatar endpoint ---------------------------------------------------------

template <class Stream>
class AvatarSession : public NetMember,
                      public SessionBase,
                      public std::enable_shared_from_this<AvatarSession<Stream>> {
 public:
  AvatarSession(Stream&& stream, std::size_t io_index, Impl& impl, std::string query_token,
                std::string peer, bool select_subprotocol)
      : NetMember(io_index),
        ws_(std::move(stream)),
        impl_(impl),
        guard_(make_limits(impl.config)),
        watch_timer_(ws_.get_executor()),
        close_timer_(ws_.get_executor()),
        query_token_(std::move(query_token)),
        peer_(std::move(peer)),
        select_subprotocol_(select_subprotocol) {}

  ~AvatarSession() override { finish(); }

  template <class Body, class Allocator>
  void run(http::request<Body, http::basic_fields<Allocator>> req) {
    ws_.read_message_max(impl_.config.read_message_max);
    ws_.auto_fragment(false);
    // No Beast idle timeout: it re-arms a timer on every read (a cancel, an aborted handler and a
    // new wait per pose), and on_watch already closes silent connections, joined or not (4005,
    // 4902), once a second. The handshake timeout also bounds the closing handshake.
    websocket::stream_base::timeout timeout{};
    timeout.handshake_timeout = std::chrono::seconds(impl_.config.handshake_timeout_s);
    timeout.idle_timeout = websocket::stream_base::none();
    timeout.keep_alive_pings = false;
    ws_.set_option(timeout);
    const bool select = select_subprotocol_;
    ws_.set_option(websocket::stream_base::decorator([select](websocket::response_type& res) {
      res.set(http::field::server, "embody-server");
      if (select)
        res.set(http::field::sec_websocket_protocol, proto::kSubprotocol);
    }));
    if constexpr (!std::is_same_v<Stream, Socket>)
      beast::get_lowest_layer(ws_).expires_never();
    ws_.async_accept(
        req, beast::bind_front_handler(&AvatarSession::on_accept, this->shared_from_this()));
  }

  // MemberSink (tick thread): post to the connection's thread and return at once. Frames
  // normally come through the room fan-out (queue_frame_here) instead.
  void send_frame(const SharedBytes& frame) override {
    net::post(ws_.get_executor(),
              [self = this->shared_from_this(), frame] { self->queue_frame(frame); });
  }
  void send_control(const SharedText& text) override {
    net::post(ws_.get_executor(),
              [self = this->shared_from_this(), text] { self->queue_control(text); });
  }
  void queue_frame_here(const SharedBytes& frame) override { queue_frame(frame); }
  void shutdown_close() override {
    net::post(ws_.get_executor(),
              [self = this->shared_from_this()] { self->close(1001, "server shutting down"); });
  }
  void replaced_close() override {
    net::post(ws_.get_executor(), [self = this->shared_from_this()] {
      self->close(static_cast<std::uint16_t>(proto::CloseCode::kReplaced), "replaced");
    });
  }

 private:
  static PoseGuardLimits make_limits(const Config& c) {
    PoseGuardLimits l;
    l.rate_hz = c.pose_rate_hz;
    l.burst = c.pose_burst;
    l.max_speed_mps = c.max_speed_mps;
    return l;
  }

  void on_accept(beast::error_code ec) {
    if (ec) {
      impl_.metrics.handshakes_refused.add("websocket_handshake");
      Log(LogLevel::kDebug, "ws_handshake_failed").kv("peer", peer_).kv("error", ec.message());
      return;
    }
    accepted_ = true;
    opened_ = SteadyClock::now();
    session_id_ = impl_.add_session(this->weak_from_this());
    impl_.metrics.connections.fetch_add(1);
    impl_.metrics.connections_total.fetch_add(1);
    Log(LogLevel::kInfo, "ws_open").kv("session", session_id_).kv("peer", peer_);
    if (impl_.shutting_down) {
      close(1001, "server shutting down");
    }
    arm_watch();
    do_read();
  }

  // Once a second: the join deadline (4005), the pose idle timeout (4902), and stalled writes
  // (4101) even when no new frame arrives to notice them.
  void arm_watch() {
    watch_timer_.expires_after(std::chrono::seconds(1));
    watch_timer_.async_wait([self = this->shared_from_this()](beast::error_code e) {
      if (!e && !self->closing_)
        self->on_watch();
    });
  }

  void on_watch() {
    const auto now = SteadyClock::now();
    if (!joined_once_ && now - opened_ > std::chrono::seconds(impl_.config.join_timeout_s)) {
      close(static_cast<std::uint16_t>(proto::CloseCode::kNotJoined), "no join");
      return;
    }
    if (slot_ && now - last_pose_ > std::chrono::seconds(impl_.config.idle_timeout_s)) {
      close(static_cast<std::uint16_t>(proto::CloseCode::kIdleTimeout), "no pose");
      return;
    }
    if (stalled()) {
      slow_consumer();
      return;
    }
    arm_watch();
  }

  void do_read() {
    ws_.async_read(rbuf_,
                   beast::bind_front_handler(&AvatarSession::on_read, this->shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t bytes) {
    if (ec) {
      if (ec == websocket::error::closed) {
        const auto code = static_cast<std::uint16_t>(ws_.reason().code);
        if (!closing_)
          impl_.metrics.closes.add(std::to_string(code));
        closing_ = true;
      } else if (ec == websocket::error::message_too_big) {
        // Beast has already sent close 1009 (read_message_max exceeded).
        if (!closing_)
          impl_.metrics.closes.add("1009");
        closing_ = true;
        Log(LogLevel::kInfo, "ws_message_too_big").kv("session", session_id_);
      } else if (!closing_) {
        impl_.metrics.closes.add("abnormal");
      }
      finish();
      return;
    }
    impl_.metrics.bytes_in.fetch_add(bytes, std::memory_order_relaxed);
    impl_.metrics.messages_in.fetch_add(1, std::memory_order_relaxed);
    const auto data = rbuf_.cdata();
    if (!closing_) {
      const double now = monotonic_s();
      bool rate_close = false;
      if (!guard_.admit_message(now, rate_close)) {
        impl_.metrics.poses_rejected.add("rate_limited");
        if (rate_close) {
          close(static_cast<std::uint16_t>(proto::CloseCode::kRateLimited),
                "pose rate far above limit");
        } else {
          send_error(proto::ErrorCode::kRateLimited, "above the pose rate limit");
        }
      } else if (ws_.got_binary()) {
        on_binary(std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(data.data()),
                                                data.size()),
                  now);
      } else {
        on_text(std::string_view(static_cast<const char*>(data.data()), data.size()), now);
      }
    }
    rbuf_.consume(rbuf_.size());
    do_read();
  }

  void on_binary(std::span<const std::uint8_t> bytes, double now) {
    if (!slot_) {
      send_error(proto::ErrorCode::kNotJoined, "join first");
      return;
    }
    proto::PoseMessage pose;
    handle_check(guard_.check_binary(bytes, now, pose), pose);
  }

  void handle_check(const PoseCheck& check, const proto::PoseMessage& pose) {
    if (check.verdict == PoseVerdict::kAccepted) {
      impl_.metrics.poses_accepted.fetch_add(1, std::memory_order_relaxed);
      slot_->post(pose);
      last_pose_ = SteadyClock::now();
      return;
    }
    impl_.metrics.poses_rejected.add(check.reason);
    if (check.verdict == PoseVerdict::kCloseInvalid) {
      close(static_cast<std::uint16_t>(proto::CloseCode::kInvalidInput), "invalid poses persisted");
    } else {
      send_error(proto::ErrorCode::kBadPose, check.reason);
    }
  }

  void on_text(std::string_view text, double now) {
    proto::ClientMessage message;
    const proto::DecodeError error = proto::decode_client_text(text, message);
    if (error != proto::DecodeError::kNone) {
      if (error == proto::DecodeError::kBadVersion) {
        send_error(proto::ErrorCode::kBadVersion, "unsupported protocol version");
        close(static_cast<std::uint16_t>(proto::CloseCode::kUnsupportedVersion), "bad version");
        return;
      }
      if (text.find("\"pose\"") != std::string_view::npos && slot_) {
        // A JSON pose that failed decoding counts like a bad binary pose.
        proto::PoseMessage none;
        handle_check(guard_.reject_decode(error), none);
        return;
      }
      if (++bad_messages_ >= 20) {
        close(static_cast<std::uint16_t>(proto::CloseCode::kProtocolError), "undecodable messages");
        return;
      }
      send_error(proto::ErrorCode::kBadMessage, proto::to_string(error));
      return;
    }
    bad_messages_ = 0;
    std::visit([&](auto& m) { on_message(m, now); }, message);
  }

  void on_message(proto::JoinMessage& m, double) {
    if (slot_) {
      send_error(proto::ErrorCode::kAlreadyJoined, "already joined");
      return;
    }
    std::string user;
    if (impl_.tokens.enabled()) {
      const std::string token = m.token.value_or(query_token_);
      proto::JoinToken parsed;
      const TokenStatus status = impl_.tokens.verify(token, m.room, unix_now_s(), &parsed);
      if (status != TokenStatus::kOk) {
        impl_.metrics.handshakes_refused.add(std::string("join_token_") +
                                             std::string(to_string(status)));
        send_error(proto::ErrorCode::kBadToken, to_string(status));
        close(static_cast<std::uint16_t>(status == TokenStatus::kExpired
                                             ? proto::CloseCode::kTokenExpired
                                             : proto::CloseCode::kBadToken),
              to_string(status));
        return;
      }
      user = parsed.user;
    }
    JoinRequest request;
    request.room = m.room;
    request.name = m.name;
    request.profile = m.profile;
    std::shared_ptr<AvatarSlot> slot;
    const JoinError e = impl_.hub.join(request, this->weak_from_this(), slot);
    if (e == JoinError::kRoomFull) {
      send_error(proto::ErrorCode::kRoomFull, "room full");
      close(static_cast<std::uint16_t>(proto::CloseCode::kRoomFull), "room full");
      return;
    }
    if (e == JoinError::kTooManyRooms) {
      send_error(proto::ErrorCode::kRoomFull, "too many rooms");
      close(static_cast<std::uint16_t>(proto::CloseCode::kServerFull), "too many rooms");
      return;
    }
    slot_ = std::move(slot);
    joined_once_ = true;
    if (!user.empty()) {
      // The token's user is the identity: a second connection replaces the first (4901).
      user_ = user;
      if (const auto previous = impl_.take_user(user_, session_id_))
        previous->replaced_close();  // close() counts it under closes{code="4901"}
    }
    last_pose_ = SteadyClock::now();
    Log(LogLevel::kInfo, "join")
        .kv("session", session_id_)
        .kv("room", m.room)
        .kv("avatar", static_cast<unsigned>(slot_->avatar_id()));
  }
  void on_message(proto::CalibrateMessage& m, double) {
    if (!slot_) {
      send_error(proto::ErrorCode::kNotJoined, "join first");
      return;
    }
    impl_.hub.calibrate(slot_, m);
  }
  void on_message(proto::LeaveMessage&, double) {
    if (slot_) {
      impl_.hub.leave(slot_);
      slot_.reset();
    }
    close(static_cast<std::uint16_t>(proto::CloseCode::kLeft), "left");
  }
  void on_message(proto::PoseMessage& m, double now) {
    if (!slot_) {
      send_error(proto::ErrorCode::kNotJoined, "join first");
      return;
    }
    handle_check(guard_.check_decoded(m, now), m);
  }
  void on_message(proto::PingMessage& m, double) {
    proto::PongMessage pong;
    pong.client_time_s = m.client_time_s;
    pong.server_time_s = impl_.hub.server_time_s();
    queue_control(std::make_shared<const std::string>(proto::to_text(pong)));
  }

  void send_error(proto::ErrorCode code, std::string_view message) {
    // At most one error of each code per second (protocol.md §6): a flood of bad input must not
    // become a flood of output.
    const auto now = SteadyClock::now();
    auto& last = last_error_[static_cast<std::size_t>(code) % last_error_.size()];
    if (last != SteadyClock::time_point{} && now - last < std::chrono::seconds(1)) {
      return;
    }
    last = now;
    proto::ErrorMessage e;
    e.code = code;
    e.message = std::string(message.substr(0, proto::kMaxErrorMessageBytes));
    queue_control(std::make_shared<const std::string>(proto::to_text(e)));
  }

  // ---- Outgoing: one write in flight; a newer frame replaces an unsent one; control kept ----

  bool stalled() const {
    return writing_ && SteadyClock::now() - write_started_ >
                           std::chrono::milliseconds(impl_.config.stall_timeout_ms);
  }

  void queue_frame(const SharedBytes& frame) {
    if (closing_ || !accepted_)
      return;
    if (stalled()) {
      slow_consumer();
      return;
    }
    if (pending_frame_) {
      impl_.metrics.frames_dropped.fetch_add(1, std::memory_order_relaxed);
      ++dropped_;
    }
    pending_frame_ = frame;
    if (!writing_)
      do_write();
  }

  void queue_control(const SharedText& text) {
    if (closing_ || !accepted_ || !text || text->empty())
      return;
    if (controls_.size() >= kMaxQueuedControls || stalled()) {
      slow_consumer();
      return;
    }
    controls_.push_back(text);
    if (!writing_)
      do_write();
  }

  void slow_consumer() {
    Log(LogLevel::kWarn, "slow_consumer").kv("session", session_id_).kv("peer", peer_);
    close(static_cast<std::uint16_t>(proto::CloseCode::kSlowConsumer), "not reading");
  }

  void do_write() {
    if (closing_) {
      writing_ = false;
      return;
    }
    if (!controls_.empty()) {
      inflight_text_ = std::move(controls_.front());
      controls_.pop_front();
      ws_.text(true);
      writing_ = true;
      write_started_ = SteadyClock::now();
      ws_.async_write(
          net::buffer(*inflight_text_),
          beast::bind_front_handler(&AvatarSession::on_write, this->shared_from_this()));
    } else if (pending_frame_) {
      inflight_frame_ = std::move(pending_frame_);
      pending_frame_.reset();
      ws_.binary(true);
      writing_ = true;
      write_started_ = SteadyClock::now();
      ws_.async_write(
          net::buffer(*inflight_frame_),
          beast::bind_front_handler(&AvatarSession::on_write, this->shared_from_this()));
    } else {
      writing_ = false;
    }
  }

  void on_write(beast::error_code ec, std::size_t bytes) {
    writing_ = false;
    if (inflight_frame_) {
      if (!ec) {
        impl_.metrics.frames_sent.fetch_add(1, std::memory_order_relaxed);
        ++sent_;
      }
      inflight_frame_.reset();
    }
    inflight_text_.reset();
    if (ec) {
      finish();
      return;
    }
    impl_.metrics.bytes_out.fetch_add(bytes, std::memory_order_relaxed);
    do_write();
  }

  // ---- Closing ----

  void close(std::uint16_t code, std::string_view reason) {
    if (closing_ || !accepted_)
      return;
    closing_ = true;
    close_code_ = code;
    impl_.metrics.closes.add(std::to_string(code));
    pending_frame_.reset();
    controls_.clear();
    leave_room();
    watch_timer_.cancel();
    // A peer that does not read never completes the closing handshake: drop the TCP connection
    // after a grace period whatever happens.
    close_timer_.expires_after(kCloseGrace);
    close_timer_.async_wait([self = this->shared_from_this()](beast::error_code e) {
      if (!e) {
        beast::error_code ignored;
        socket_of(self->ws_).shutdown(tcp::socket::shutdown_both, ignored);
        socket_of(self->ws_).close(ignored);
      }
    });
    websocket::close_reason cr(static_cast<websocket::close_code>(code),
                               std::string(reason.substr(0, 120)));
    ws_.async_close(cr, [self = this->shared_from_this()](beast::error_code) {});
  }

  void leave_room() {
    if (slot_) {
      impl_.hub.leave(slot_);
      slot_.reset();
    }
  }

  void finish() {
    if (finished_)
      return;
    finished_ = true;
    leave_room();
    if (!user_.empty())
      impl_.release_user(user_, session_id_);
    beast::error_code ignored;
    watch_timer_.cancel();
    close_timer_.cancel();
    if (accepted_) {
      impl_.remove_session(session_id_);
      impl_.metrics.connections.fetch_sub(1);
      const double secs = std::chrono::duration<double>(SteadyClock::now() - opened_).count();
      Log(LogLevel::kInfo, "ws_close")
          .kv("session", session_id_)
          .kv("code", static_cast<unsigned>(close_code_))
          .kv("seconds", secs)
          .kv("frames_sent", sent_)
          .kv("frames_dropped", dropped_);
    }
  }

  websocket::stream<Stream> ws_;
  Impl& impl_;
  PoseGuard guard_;
  beast::flat_buffer rbuf_;
  Timer watch_timer_;
  Timer close_timer_;
  std::string query_token_;
  std::string user_;  // the token's user once joined (tokens enabled), else empty
  std::string peer_;
  bool select_subprotocol_;
  std::shared_ptr<AvatarSlot> slot_;
  std::deque<SharedText> controls_;
  SharedBytes pending_frame_;
  SharedBytes inflight_frame_;
  SharedText inflight_text_;
  bool writing_ = false;
  bool closing_ = false;
  bool accepted_ = false;
  bool finished_ = false;
  SteadyClock::time_point write_started_{};
  SteadyClock::time_point opened_{};
  SteadyClock::time_point last_pose_{};
  std::array<SteadyClock::time_point, proto::kErrorCodeCount> last_error_{};
  bool joined_once_ = false;
  int bad_messages_ = 0;
  std::uint16_t close_code_ = 0;
  std::uint64_t session_id_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t dropped_ = 0;
};

// ---- WebSocket: the conformance echo (test profile only) -------------------------------------

template <class Stream>
class EchoSession : public std::enable_shared_from_this<EchoSession<Stream>> {
 public:
  explicit EchoSession(Stream&& stream) : ws_(std::move(stream)) {}
  template <class Body, class Allocator>
  void run(http::request<Body, http::basic_fields<Allocator>> req) {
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

// ---- HTTP ----------------------------------------------------------------------------------

template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  static constexpr bool kTls = !std::is_same_v<Stream, PlainStream>;

  HttpSession(Stream&& stream, std::size_t io_index, Impl& impl, std::string peer)
      : stream_(std::move(stream)), io_index_(io_index), impl_(impl), peer_(std::move(peer)) {}

  void run() {
    if constexpr (kTls) {
      beast::get_lowest_layer(stream_).expires_after(
          std::chrono::seconds(impl_.config.handshake_timeout_s));
      stream_.async_handshake(ssl::stream_base::server,
                              [self = this->shared_from_this()](beast::error_code ec) {
                                if (ec) {
                                  self->impl_.metrics.handshakes_refused.add("tls");
                                  return;
                                }
                                self->do_read();
                              });
    } else {
      do_read();
    }
  }

 private:
  void do_read() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    parser_->body_limit(16 * 1024);
    beast::get_lowest_layer(stream_).expires_after(
        std::chrono::seconds(impl_.config.handshake_timeout_s));
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::on_read, this->shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream) {
      do_close();
      return;
    }
    if (ec)
      return;
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) {
      upgrade(std::move(req));
      return;
    }
    impl_.metrics.http_requests.fetch_add(1, std::memory_order_relaxed);
    respond(req);
  }

  void refuse(const http::request<http::string_body>& req, http::status status,
              std::string_view reason, std::string body) {
    impl_.metrics.handshakes_refused.add(reason);
    Log(LogLevel::kInfo, "ws_refused").kv("peer", peer_).kv("reason", reason);
    auto res = make_response(req, status, "text/plain; charset=utf-8", std::move(body));
    res.keep_alive(false);
    send(std::move(res));
  }

  void upgrade(http::request<http::string_body> req) {
    const std::string target(req.target());
    const std::string_view path = path_of(target);
    // Autobahn clients (kosoku) connect to "/": in the test profile both paths echo.
    const bool echo = impl_.config.conformance && (path == kEchoPath || path == "/");
    if (!echo && path != proto::kEndpointPath) {
      refuse(req, http::status::not_found, "path", "no WebSocket endpoint here\n");
      return;
    }
    if (impl_.shutting_down) {
      refuse(req, http::status::service_unavailable, "shutting_down", "shutting down\n");
      return;
    }
    if (!echo) {
      if (auto it = req.find(http::field::origin); it != req.end()) {
        if (!impl_.origin_allowed(std::string_view(it->value().data(), it->value().size()))) {
          refuse(req, http::status::forbidden, "origin", "origin not allowed\n");
          return;
        }
      }
      bool select = false;
      if (auto it = req.find(http::field::sec_websocket_protocol); it != req.end()) {
        if (!offers_subprotocol(std::string_view(it->value().data(), it->value().size()),
                                proto::kSubprotocol)) {
          refuse(req, http::status::bad_request, "subprotocol", "subprotocol embody.v1 required\n");
          return;
        }
        select = true;
      }
      std::string token = query_param(target, "token");
      if (impl_.tokens.enabled() && !token.empty()) {
        const TokenStatus status = impl_.tokens.verify(token, {}, unix_now_s());
        if (status != TokenStatus::kOk) {
          refuse(req, http::status::unauthorized,
                 std::string("token_") + std::string(to_string(status)),
                 std::string("bad token: ") + std::string(to_string(status)) + "\n");
          return;
        }
      }
      if (static_cast<int>(impl_.session_count()) >= impl_.config.max_connections) {
        refuse(req, http::status::service_unavailable, "server_full", "server full\n");
        return;
      }
      beast::get_lowest_layer(stream_).expires_never();
      using Ws = AvatarStream<Stream>;
      if constexpr (std::is_same_v<Ws, Socket>) {
        std::make_shared<AvatarSession<Ws>>(stream_.release_socket(), io_index_, impl_,
                                            std::move(token), peer_, select)
            ->run(std::move(req));
      } else {
        std::make_shared<AvatarSession<Ws>>(std::move(stream_), io_index_, impl_, std::move(token),
                                            peer_, select)
            ->run(std::move(req));
      }
      return;
    }
    beast::get_lowest_layer(stream_).expires_never();
    std::make_shared<EchoSession<Stream>>(std::move(stream_))->run(std::move(req));
  }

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

  void respond(const http::request<http::string_body>& req) {
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      auto res =
          make_response(req, http::status::method_not_allowed, "text/plain", "GET or HEAD\n");
      res.set(http::field::allow, "GET, HEAD");
      send(std::move(res));
      return;
    }
    const std::string_view path = path_of(req.target());
    if (path == "/healthz") {
      send(make_response(req, http::status::ok, "text/plain; charset=utf-8", "ok\n"));
    } else if (path == "/readyz") {
      const bool ready = impl_.hub.running() && !impl_.shutting_down;
      send(make_response(req, ready ? http::status::ok : http::status::service_unavailable,
                         "text/plain; charset=utf-8", ready ? "ready\n" : "not ready\n"));
    } else if (path == "/metrics") {
      send(make_response(req, http::status::ok, "text/plain; version=0.0.4; charset=utf-8",
                         impl_.metrics.render_prometheus()));
    } else if (path == "/v1/rooms") {
      send(make_response(req, http::status::ok, "application/json", impl_.hub.rooms_json()));
    } else {
      StaticFile file;
      if (impl_.files.load(path, file)) {
        send(make_response(req, http::status::ok, file.content_type, std::move(file.body)));
      } else if (path == "/" && !impl_.files.enabled()) {
        send(make_response(
            req, http::status::ok, "text/html; charset=utf-8",
            "<!doctype html><title>embody-server</title><p>embody-server is running. "
            "No web viewer configured (--web-root). See <a href=\"/v1/rooms\">/v1/rooms</a> "
            "and <a href=\"/metrics\">/metrics</a>.</p>\n"));
      } else {
        send(make_response(req, http::status::not_found, "text/plain; charset=utf-8",
                           "not found\n"));
      }
    }
  }

  void send(http::response<http::string_body>&& res) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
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

  void do_close() {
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

  Stream stream_;
  const std::size_t io_index_;
  Impl& impl_;
  std::string peer_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<void> response_;
};

}  // namespace

// ---- Listener and lifecycle ----------------------------------------------------------------

void NetServer::Impl::RoomFanout::deliver(std::shared_ptr<const RoomFrame> room) {
  // Which network thread owns each member (at most 8 threads, config.cpp; at most
  // kMaxAvatarsPerFrame members). Sinks in the server are all AvatarSessions; anything else still
  // gets its frame through send_frame.
  constexpr std::uint8_t kNotNet = 0xFF;
  std::array<std::uint8_t, proto::kMaxAvatarsPerFrame> lane{};
  unsigned threads = 0;
  const std::size_t n = std::min(room->members.size(), lane.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (auto* member = dynamic_cast<NetMember*>(room->members[i].get())) {
      lane[i] = static_cast<std::uint8_t>(member->io_index());
      threads |= 1u << member->io_index();
    } else {
      lane[i] = kNotNet;
      room->members[i]->send_frame(room->frame);
    }
  }
  for (std::size_t t = 0; threads != 0; ++t, threads >>= 1) {
    if ((threads & 1u) == 0)
      continue;
    net::post(*impl.io[t], [room, t, lane, n] {
      for (std::size_t i = 0; i < n; ++i) {
        if (lane[i] == t)  // a NetMember (checked above) owned by this thread
          static_cast<NetMember*>(room->members[i].get())->queue_frame_here(room->frame);
      }
    });
  }
}

void NetServer::Impl::do_accept() {
  const std::size_t index = next_io++ % io.size();
  acceptor.async_accept(*io[index], [this, index](beast::error_code ec, Socket socket) {
    if (ec) {
      if (ec == net::error::operation_aborted || !acceptor.is_open())
        return;
      Log(LogLevel::kWarn, "accept_failed").kv("error", ec.message());
    } else {
      beast::error_code ignored;
      socket.set_option(tcp::no_delay(true), ignored);  // frames leave at once, no Nagle delay
      socket.set_option(net::socket_base::send_buffer_size(config.send_buffer_bytes), ignored);
      std::string peer;
      {
        auto ep = socket.remote_endpoint(ignored);
        peer = ep.address().to_string() + ":" + std::to_string(ep.port());
      }
      // Start the session on its own thread: from here on only that thread touches it.
      net::post(socket.get_executor(), [this, index, peer = std::move(peer),
                                        socket = std::move(socket)]() mutable {
        if (tls) {
          std::make_shared<HttpSession<TlsStream>>(TlsStream(PlainStream(std::move(socket)), *tls),
                                                   index, *this, std::move(peer))
              ->run();
        } else {
          std::make_shared<HttpSession<PlainStream>>(PlainStream(std::move(socket)), index, *this,
                                                     std::move(peer))
              ->run();
        }
      });
    }
    if (!shutting_down)
      do_accept();
  });
}

void NetServer::Impl::begin_shutdown(std::string_view why) {
  if (shutting_down.exchange(true))
    return;
  shutdown_began = SteadyClock::now();
  Log(LogLevel::kInfo, "shutdown_begin").kv("reason", why).kv("sessions", session_count());
  beast::error_code ignored;
  acceptor.close(ignored);
  std::vector<std::shared_ptr<SessionBase>> live;
  {
    std::lock_guard lock(sessions_mutex);
    for (auto& [id, weak] : sessions) {
      if (auto s = weak.lock())
        live.push_back(std::move(s));
    }
  }
  for (auto& s : live)
    s->shutdown_close();
  poll_shutdown();
}

void NetServer::Impl::poll_shutdown() {
  // Every client gets its 1001 at once; the closing handshakes have until 2 s, then we stop.
  const bool all_closed = session_count() == 0;
  if (all_closed || SteadyClock::now() - shutdown_began > std::chrono::milliseconds(2000)) {
    Log(LogLevel::kInfo, "shutdown_network_done").kv("sessions_left", session_count());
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
  impl_->hub.set_frame_fanout(nullptr);  // the hub is stopped by now (server.h)
}

void NetServer::listen() {
  Impl& s = *impl_;
  if (s.config.tls_enabled()) {
    s.tls.emplace(ssl::context::tls_server);
    s.tls->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 |
                       ssl::context::no_sslv3 | ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1 |
                       ssl::context::single_dh_use);
    s.tls->use_certificate_chain_file(s.config.tls_cert);
    s.tls->use_private_key_file(s.config.tls_key, ssl::context::pem);
  }
  const auto address =
      net::ip::make_address(s.config.listen == "localhost" ? "127.0.0.1" : s.config.listen);
  const tcp::endpoint endpoint(address, s.config.port);
  s.acceptor.open(endpoint.protocol());
  s.acceptor.set_option(net::socket_base::reuse_address(true));
  s.acceptor.bind(endpoint);
  s.acceptor.listen(net::socket_base::max_listen_connections);
  const std::uint16_t bound = s.acceptor.local_endpoint().port();
  if (!s.config.port_file.empty()) {
    const std::string tmp = s.config.port_file + ".tmp";
    {
      std::ofstream out(tmp);
      out << bound << "\n";
    }
    std::rename(tmp.c_str(), s.config.port_file.c_str());
  }
  Log(LogLevel::kInfo, "listening")
      .kv("address", s.config.listen)
      .kv("port", static_cast<unsigned>(bound))
      .kv("tls", s.config.tls_enabled())
      .kv("tokens", s.tokens.enabled())
      .kv("endpoint", proto::kEndpointPath)
      .kv("conformance", s.config.conformance);
}

std::uint16_t NetServer::port() const {
  return impl_->acceptor.local_endpoint().port();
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
  s.do_accept();
  std::vector<std::thread> extra;
  for (std::size_t i = 1; i < s.io.size(); ++i)
    extra.emplace_back([&s, i] { s.io[i]->run(); });
  s.ioc.run();
  for (auto& t : extra)
    t.join();
}

}  // namespace embody::server
