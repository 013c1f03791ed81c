// The avatar WebSocket endpoint (proto::kEndpointPath): one client's session from the accepted
// upgrade to the close. It reads poses and control messages (PoseGuard, then the hub), and is
// the hub's MemberSink for that client: frames and control messages out, one async_write in
// flight, a bounded outgoing queue, join / idle / stall deadlines and a bounded close.
//
// Templated on the WebSocket's next layer: the bare Socket (plain) or TlsStream, instantiated in
// avatar_session.cpp; tests instantiate it on an in-memory stream (include
// avatar_session_impl.h for the definitions). It lives by shared_from_this in its handlers and
// is pinned to one network thread (lane), so its handlers never run concurrently.
#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "embody/proto/messages.h"
#include "embody/proto/wire.h"
#include "net/asio_types.h"
#include "net/shared_state.h"
#include "sim/hub.h"
#include "sim/pose_guard.h"
#include "sim/rate_budget.h"

namespace embody::server {

template <class Stream>
class AvatarSession : public MemberSink,
                      public ClosableSession,
                      public std::enable_shared_from_this<AvatarSession<Stream>> {
 public:
  /// Control messages queued beyond this close the session with 4101 (slow consumer): they are
  /// never dropped.
  static constexpr std::size_t kMaxQueuedControls = 64;
  /// After close() the TCP connection is dropped this long later, whether or not the peer
  /// completed the closing handshake.
  static constexpr std::chrono::milliseconds kCloseGrace{1500};
  /// The reason of the 1001 close on shutdown (SIGTERM, SIGINT): the server is going, the room
  /// is not, so the client reconnects with backoff and rejoins it (behind a room-affine gateway,
  /// on the server that owns the room now).
  static constexpr std::string_view kDrainReason = "server draining: reconnect and rejoin";
  /// Undecodable text messages in a row that close the session with 4000 (protocol error).
  static constexpr int kMaxBadMessagesInARow = 20;

  /// `stream` is connected and past any TLS handshake; `lane` is the index of the network thread
  /// whose io_context runs its executor. `query_token` is the upgrade URL's ?token= (used when a
  /// join carries none). `url_room` is the upgrade URL's ?room= (empty: none named); a join for
  /// another room is refused with room_mismatch (4008). The upgrade was checked to offer
  /// proto::kSubprotocol, which the answer selects.
  /// `pending` is the connection's slot among those not joined yet (null: not counted); it is
  /// released once the join succeeds.
  AvatarSession(Stream&& stream, std::size_t lane, SharedState& state, std::string query_token,
                std::string url_room, std::string peer,
                std::unique_ptr<PendingSlot> pending = nullptr);
  ~AvatarSession() override;
  AvatarSession(const AvatarSession&) = delete;
  AvatarSession& operator=(const AvatarSession&) = delete;

  /// Answers the upgrade `req` and starts reading (on the session's thread).
  void run(http::request<http::string_body> req);

  // MemberSink (tick thread): post to the connection's thread and return at once. Frames
  // normally come through the room fan-out (send_frame_on_lane) instead.
  void send_frame(const SharedBytes& frame) override;
  void send_control(const SharedText& text) override;
  std::size_t lane() const override { return lane_; }
  /// On the session's own thread only (RoomFanout).
  void send_frame_on_lane(const SharedBytes& frame) override { queue_frame(frame); }

  // ClosableSession (any thread).
  void shutdown_close() override;
  void replaced_close() override;

 private:
  using Timer = SteadyTimer<typename websocket::stream<Stream>::executor_type>;

  void on_accept(beast::error_code ec);
  void arm_watch();
  void on_watch();

  // Incoming.
  void do_read();
  void on_read(beast::error_code ec, std::size_t bytes);
  /// Applies a rate budget's verdict: true to go on; otherwise counts `rejected{rate_limited}`
  /// and sends rate_limited (`what`), or closes with 4100 on a flood.
  bool admit(RateVerdict verdict, LabeledCounter& rejected, std::string_view what);
  void on_binary(std::span<const std::uint8_t> bytes, double now);
  void handle_check(const PoseCheck& check, const proto::PoseMessage& pose);
  void on_text(std::string_view text, double now);
  void on_message(proto::JoinMessage& m, double now);
  void on_message(proto::CalibrateMessage& m, double now);
  void on_message(proto::LeaveMessage& m, double now);
  void on_message(proto::PoseMessage& m, double now);
  void on_message(proto::PingMessage& m, double now);
  void send_error(proto::ErrorCode code, std::string_view message);

  // Outgoing: one write in flight; a newer frame replaces an unsent one; control kept.
  bool stalled() const;
  void queue_frame(const SharedBytes& frame);
  void queue_control(const SharedText& text);
  void slow_consumer();
  void do_write();
  void on_write(beast::error_code ec, std::size_t bytes);

  // Closing.
  /// Stops frames, leaves the room and closes with `code` once the control messages already
  /// queued (such as the error that explains the close) are written.
  void close(std::uint16_t code, std::string_view reason);
  void send_close();
  void drop_connection();
  void leave_room();
  void finish();

  websocket::stream<Stream> ws_;
  const std::size_t lane_;
  SharedState& state_;
  PoseGuard guard_;
  RateBudget control_budget_;  // control messages: separate from the poses' budget in guard_
  beast::flat_buffer rbuf_;
  Timer watch_timer_;
  Timer close_timer_;
  std::string query_token_;
  std::string url_room_;  // ?room= of the upgrade, empty when none was named
  std::string user_;      // the token's user once joined (tokens enabled), else empty
  std::string peer_;
  std::unique_ptr<PendingSlot> pending_;
  std::shared_ptr<AvatarSlot> slot_;
  std::deque<SharedText> controls_;
  SharedBytes pending_frame_;
  SharedBytes inflight_frame_;
  SharedText inflight_text_;
  bool writing_ = false;
  bool closing_ = false;
  bool accepted_ = false;
  bool finished_ = false;
  bool close_sent_ = false;
  websocket::close_reason close_reason_;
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

/// The WebSocket layer under an avatar session upgraded from an HTTP session on `HttpStream`: the
/// bare socket for plain connections, the TLS stream otherwise.
template <class HttpStream>
using AvatarStream =
    std::conditional_t<std::is_same_v<HttpStream, PlainStream>, Socket, HttpStream>;

extern template class AvatarSession<Socket>;
extern template class AvatarSession<TlsStream>;

}  // namespace embody::server
