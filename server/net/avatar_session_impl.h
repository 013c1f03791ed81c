// The definitions of AvatarSession<Stream> (avatar_session.h): start, the watch timer, the
// outgoing queue and closing here, the incoming half in avatar_session_input.h. Included by
// avatar_session.cpp, which instantiates the server's two stream types, and by tests that
// instantiate others.
#pragma once

#include <boost/asio/post.hpp>

#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "net/avatar_session.h"
#include "net/avatar_session_input.h"
#include "sim/log.h"

namespace embody::server {

namespace avatar_session_detail {

inline PoseGuardLimits make_limits(const Config& c) {
  PoseGuardLimits l;
  l.rate_hz = c.pose_rate_hz;
  l.burst = c.pose_burst;
  l.max_speed_mps = c.max_speed_mps;
  return l;
}

inline RateBudgetLimits control_limits(const Config& c) {
  RateBudgetLimits l;
  l.rate_hz = c.control_rate_hz;
  l.burst = c.control_burst;
  return l;
}

}  // namespace avatar_session_detail

template <class Stream>
AvatarSession<Stream>::AvatarSession(Stream&& stream, std::size_t lane, SharedState& state,
                                     std::string query_token, std::string url_room,
                                     std::string peer, std::unique_ptr<PendingSlot> pending)
    : ws_(std::move(stream)),
      lane_(lane),
      state_(state),
      guard_(avatar_session_detail::make_limits(state.config())),
      control_budget_(avatar_session_detail::control_limits(state.config())),
      watch_timer_(ws_.get_executor()),
      close_timer_(ws_.get_executor()),
      query_token_(std::move(query_token)),
      url_room_(std::move(url_room)),
      peer_(std::move(peer)),
      pending_(std::move(pending)) {}

template <class Stream>
AvatarSession<Stream>::~AvatarSession() {
  finish();
}

template <class Stream>
void AvatarSession<Stream>::run(http::request<http::string_body> req) {
  const Config& config = state_.config();
  ws_.read_message_max(config.read_message_max);
  ws_.auto_fragment(false);
  // No Beast idle timeout: it re-arms a timer on every read (a cancel, an aborted handler and a
  // new wait per pose), and on_watch already closes silent connections, joined or not (4005,
  // 4902), once a second. The handshake timeout also bounds the closing handshake.
  websocket::stream_base::timeout timeout{};
  timeout.handshake_timeout = std::chrono::seconds(config.handshake_timeout_s);
  timeout.idle_timeout = websocket::stream_base::none();
  timeout.keep_alive_pings = false;
  ws_.set_option(timeout);
  ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
    res.set(http::field::server, "embody-server");
    res.set(http::field::sec_websocket_protocol, proto::kSubprotocol);
  }));
  auto& lowest = beast::get_lowest_layer(ws_);
  if constexpr (requires { lowest.expires_never(); })
    lowest.expires_never();  // Beast's stream under TLS: the HTTP session's deadline is over
  ws_.async_accept(req,
                   beast::bind_front_handler(&AvatarSession::on_accept, this->shared_from_this()));
}

template <class Stream>
void AvatarSession<Stream>::send_frame(const SharedBytes& frame) {
  net::post(ws_.get_executor(),
            [self = this->shared_from_this(), frame] { self->queue_frame(frame); });
}

template <class Stream>
void AvatarSession<Stream>::send_control(const SharedText& text) {
  net::post(ws_.get_executor(),
            [self = this->shared_from_this(), text] { self->queue_control(text); });
}

template <class Stream>
void AvatarSession<Stream>::shutdown_close() {
  net::post(ws_.get_executor(),
            [self = this->shared_from_this()] { self->close(1001, kDrainReason); });
}

template <class Stream>
void AvatarSession<Stream>::replaced_close() {
  net::post(ws_.get_executor(), [self = this->shared_from_this()] {
    self->close(static_cast<std::uint16_t>(proto::CloseCode::kReplaced), "replaced");
  });
}

template <class Stream>
void AvatarSession<Stream>::on_accept(beast::error_code ec) {
  Metrics& metrics = state_.metrics();
  if (ec) {
    metrics.handshakes_refused.add("websocket_handshake");
    Log(LogLevel::kDebug, "ws_handshake_failed").kv("peer", peer_).kv("error", ec.message());
    return;
  }
  accepted_ = true;
  opened_ = SteadyClock::now();
  session_id_ = state_.add_session(this->weak_from_this());
  metrics.connections.fetch_add(1);
  metrics.connections_total.fetch_add(1);
  Log(LogLevel::kInfo, "ws_open").kv("session", session_id_).kv("peer", peer_);
  if (state_.shutting_down()) {
    close(1001, kDrainReason);
  }
  arm_watch();
  do_read();
}

// Once a second: the join deadline (4005), the pose idle timeout (4902), and stalled writes
// (4101) even when no new frame arrives to notice them.
template <class Stream>
void AvatarSession<Stream>::arm_watch() {
  watch_timer_.expires_after(std::chrono::seconds(1));
  watch_timer_.async_wait([self = this->shared_from_this()](beast::error_code e) {
    // finish() cancels the timer, but a wait that had already completed is queued and runs
    // anyway: a finished session must not re-arm the watch (it would live on, socket and all).
    if (!e && !self->closing_ && !self->finished_)
      self->on_watch();
  });
}

template <class Stream>
void AvatarSession<Stream>::on_watch() {
  const Config& config = state_.config();
  const auto now = SteadyClock::now();
  if (!joined_once_ && now - opened_ > std::chrono::seconds(config.join_timeout_s)) {
    close(static_cast<std::uint16_t>(proto::CloseCode::kNotJoined), "no join");
    return;
  }
  if (slot_ && now - last_pose_ > std::chrono::seconds(config.idle_timeout_s)) {
    close(static_cast<std::uint16_t>(proto::CloseCode::kIdleTimeout), "no pose");
    return;
  }
  if (stalled()) {
    slow_consumer();
    return;
  }
  arm_watch();
}

// ---- Outgoing: one write in flight; a newer frame replaces an unsent one; control kept ----

template <class Stream>
bool AvatarSession<Stream>::stalled() const {
  return writing_ && SteadyClock::now() - write_started_ >
                         std::chrono::milliseconds(state_.config().stall_timeout_ms);
}

template <class Stream>
void AvatarSession<Stream>::queue_frame(const SharedBytes& frame) {
  if (closing_ || !accepted_)
    return;
  if (stalled()) {
    slow_consumer();
    return;
  }
  if (pending_frame_) {
    state_.metrics().frames_dropped.fetch_add(1, std::memory_order_relaxed);
    ++dropped_;
  }
  pending_frame_ = frame;
  if (!writing_)
    do_write();
}

template <class Stream>
void AvatarSession<Stream>::queue_control(const SharedText& text) {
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

template <class Stream>
void AvatarSession<Stream>::slow_consumer() {
  Log(LogLevel::kWarn, "slow_consumer").kv("session", session_id_).kv("peer", peer_);
  controls_.clear();  // a peer that does not read would never take them: close at once
  close(static_cast<std::uint16_t>(proto::CloseCode::kSlowConsumer), "not reading");
}

template <class Stream>
void AvatarSession<Stream>::do_write() {
  if (closing_ && controls_.empty()) {
    writing_ = false;
    send_close();  // after the control messages queued before the close (an error, say)
    return;
  }
  if (!controls_.empty()) {
    inflight_text_ = std::move(controls_.front());
    controls_.pop_front();
    ws_.text(true);
    writing_ = true;
    write_started_ = SteadyClock::now();
    ws_.async_write(net::buffer(*inflight_text_),
                    beast::bind_front_handler(&AvatarSession::on_write, this->shared_from_this()));
  } else if (pending_frame_) {
    inflight_frame_ = std::move(pending_frame_);
    pending_frame_.reset();
    ws_.binary(true);
    writing_ = true;
    write_started_ = SteadyClock::now();
    ws_.async_write(net::buffer(*inflight_frame_),
                    beast::bind_front_handler(&AvatarSession::on_write, this->shared_from_this()));
  } else {
    writing_ = false;
  }
}

template <class Stream>
void AvatarSession<Stream>::on_write(beast::error_code ec, std::size_t bytes) {
  Metrics& metrics = state_.metrics();
  writing_ = false;
  if (inflight_frame_) {
    if (!ec) {
      metrics.frames_sent.fetch_add(1, std::memory_order_relaxed);
      ++sent_;
    }
    inflight_frame_.reset();
  }
  inflight_text_.reset();
  if (ec) {
    finish();
    return;
  }
  metrics.bytes_out.fetch_add(bytes, std::memory_order_relaxed);
  do_write();
}

// ---- Closing ----

template <class Stream>
void AvatarSession<Stream>::close(std::uint16_t code, std::string_view reason) {
  if (closing_ || !accepted_)
    return;
  closing_ = true;
  close_code_ = code;
  state_.metrics().closes.add(std::to_string(code));
  pending_frame_.reset();  // the control messages already queued (an error) still go first
  leave_room();
  watch_timer_.cancel();
  // A peer that does not read never completes the closing handshake: drop the TCP connection
  // after a grace period whatever happens.
  close_timer_.expires_after(kCloseGrace);
  close_timer_.async_wait([self = this->shared_from_this()](beast::error_code e) {
    if (!e)
      self->drop_connection();
  });
  close_reason_ = websocket::close_reason(static_cast<websocket::close_code>(code),
                                          std::string(reason.substr(0, 120)));
  if (!writing_)
    send_close();  // otherwise on_write sends the queued controls, then the close
}

template <class Stream>
void AvatarSession<Stream>::send_close() {
  if (close_sent_)
    return;
  close_sent_ = true;
  ws_.async_close(close_reason_, [self = this->shared_from_this()](beast::error_code) {});
}

template <class Stream>
void AvatarSession<Stream>::drop_connection() {
  auto& lowest = beast::get_lowest_layer(ws_);
  beast::error_code ignored;
  if constexpr (requires { lowest.socket(); }) {  // Beast's stream (under TLS)
    lowest.socket().shutdown(tcp::socket::shutdown_both, ignored);
    lowest.socket().close(ignored);
  } else if constexpr (std::is_same_v<std::decay_t<decltype(lowest)>, Socket>) {
    lowest.shutdown(tcp::socket::shutdown_both, ignored);
    lowest.close(ignored);
  } else {  // an in-memory test stream
    lowest.close();
  }
}

template <class Stream>
void AvatarSession<Stream>::leave_room() {
  if (slot_) {
    state_.hub().leave(slot_);
    slot_.reset();
  }
}

template <class Stream>
void AvatarSession<Stream>::finish() {
  if (finished_)
    return;
  finished_ = true;
  pending_.reset();
  leave_room();
  if (!user_.empty())
    state_.release_user(user_, session_id_);
  watch_timer_.cancel();
  close_timer_.cancel();
  if (accepted_) {
    state_.remove_session(session_id_);
    state_.metrics().connections.fetch_sub(1);
    const double secs = std::chrono::duration<double>(SteadyClock::now() - opened_).count();
    Log(LogLevel::kInfo, "ws_close")
        .kv("session", session_id_)
        .kv("code", static_cast<unsigned>(close_code_))
        .kv("seconds", secs)
        .kv("frames_sent", sent_)
        .kv("frames_dropped", dropped_);
  }
}

}  // namespace embody::server
