// AvatarSession's outgoing queue and close paths in memory: the session runs on a
// beast::test::stream pair (no sockets) behind a send window that the test opens and closes, so a
// peer that stops reading is a write that never completes, exactly as a full socket buffer makes
// it. Each test asserts the metrics the operator sees (frames_sent / frames_dropped, closes by
// code, the connections gauge) and that the session object is gone at the end.
#include "net/avatar_session_impl.h"

#include <gtest/gtest.h>

#include <boost/beast/_experimental/test/stream.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "embody/proto/binary.h"

namespace embody::server {
namespace {

using TestStream = beast::test::stream;

/// The bytes a peer will still take before writes wait (its socket buffer). A write that finds
/// no room parks until open() or the stream's close().
struct SendWindow {
  std::size_t bytes_left = std::numeric_limits<std::size_t>::max();
  std::function<void(beast::error_code)> parked;  // resumes (no error) or fails the waiting write

  void open() {
    bytes_left = std::numeric_limits<std::size_t>::max();
    resume({});
  }
  void resume(beast::error_code ec) {
    if (auto p = std::exchange(parked, nullptr))
      p(ec);
  }
  bool write_waiting() const { return static_cast<bool>(parked); }
};

/// beast::test::stream with a SendWindow on its writes. It is its own lowest layer, so the
/// session's drop_connection() calls close() here, which fails a parked write as a socket's close
/// would (operation_aborted).
class WindowedStream {
 public:
  using executor_type = TestStream::executor_type;

  WindowedStream(TestStream inner, std::shared_ptr<SendWindow> window)
      : inner_(std::move(inner)), window_(std::move(window)) {}
  WindowedStream(WindowedStream&&) = default;

  executor_type get_executor() { return inner_.get_executor(); }
  TestStream& inner() { return inner_; }

  void close() {
    inner_.close();
    window_->resume(net::error::operation_aborted);
  }

  template <class Buffers, class Handler>
  auto async_read_some(const Buffers& buffers, Handler&& handler) {
    return inner_.async_read_some(buffers, std::forward<Handler>(handler));
  }

  template <class Buffers, class Handler>
  auto async_write_some(const Buffers& buffers, Handler&& handler) {
    return net::async_initiate<Handler, void(beast::error_code, std::size_t)>(
        [this](auto h, const Buffers& b) { start_write(b, std::move(h)); }, handler, buffers);
  }

 private:
  template <class Buffers, class Handler>
  void start_write(const Buffers& buffers, Handler handler) {
    if (window_->bytes_left == 0) {
      auto held = std::make_shared<Handler>(std::move(handler));
      window_->parked = [this, buffers, held](beast::error_code ec) {
        if (ec) {
          net::post(get_executor(), [held, ec] { std::move (*held)(ec, std::size_t{0}); });
          return;
        }
        start_write(buffers, std::move(*held));
      };
      return;
    }
    const std::size_t n = std::min(window_->bytes_left, beast::buffer_bytes(buffers));
    window_->bytes_left -= n;
    inner_.async_write_some(beast::buffers_prefix(n, buffers), std::move(handler));
  }

  TestStream inner_;
  std::shared_ptr<SendWindow> window_;
};

// The WebSocket layer tears the transport down (after the closing handshake) and closes it (on a
// failed one) through these, found by ADL.
template <class Handler>
void async_teardown(beast::role_type role, WindowedStream& s, Handler&& handler) {
  beast::test::async_teardown(role, s.inner(), std::forward<Handler>(handler));
}
void beast_close_socket(WindowedStream& s) {
  s.close();
}

using Session = AvatarSession<WindowedStream>;

constexpr char kJoin[] =
    R"({"type":"join","version":1,"room":"lobby","name":"Ana","profile":{"sex":"female","mass_kg":62.5}})";

std::vector<std::uint8_t> standing_pose(std::uint32_t seq) {
  proto::PoseMessage p;
  p.seq = seq;
  p.client_time_s = seq / 1000.0;
  p.valid_mask = 0b111;
  p.devices[0].position_ws = {0.f, 1.65f, 0.f};
  p.devices[1].position_ws = {-0.25f, 1.0f, -0.15f};
  p.devices[2].position_ws = {0.25f, 1.0f, -0.15f};
  std::vector<std::uint8_t> bytes(proto::kPoseBinaryBytes);
  EXPECT_TRUE(proto::encode_pose_binary(p, bytes).ok());
  return bytes;
}

SharedBytes frame_of(std::uint8_t tag, std::size_t size = 200) {
  return std::make_shared<const std::vector<std::uint8_t>>(size, tag);
}

class AvatarSessionTest : public ::testing::Test {
 protected:
  AvatarSessionTest() {
    config_.stall_timeout_ms = 60'000;  // tests that want a stall set their own
    config_.join_timeout_s = 60;        // the sessions here never join
  }

  /// Upgrades a session over the in-memory pair and returns it once the client's handshake is
  /// done. The session keeps only a weak reference in the test: it lives by its own handlers.
  /// `url_room` is the upgrade URL's ?room= (empty: none named).
  std::weak_ptr<Session> open_session(std::string url_room = {}) {
    TestStream server_side(ioc_);
    client_.next_layer().connect(server_side);
    bool handshake_done = false;
    beast::error_code handshake_ec;
    client_.set_option(websocket::stream_base::decorator([](websocket::request_type& req) {
      req.set(http::field::sec_websocket_protocol, proto::kSubprotocol);
    }));
    client_.async_handshake("127.0.0.1", std::string(proto::kEndpointPath),
                            [&](beast::error_code ec) {
                              handshake_ec = ec;
                              handshake_done = true;
                            });
    run_until([&] { return server_side.buffer().size() > 0; });
    http::request<http::string_body> req;
    beast::flat_buffer buffer;
    http::read(server_side, buffer, req);
    auto session = std::make_shared<Session>(WindowedStream(std::move(server_side), window_), 0,
                                             state_, "", std::move(url_room), "test-peer");
    session->run(std::move(req));
    run_until([&] { return handshake_done; });
    EXPECT_FALSE(handshake_ec) << handshake_ec.message();
    EXPECT_EQ(metrics_.connections.load(), 1);
    return session;
  }

  /// Client side: collect every message the session sends until the connection ends.
  void start_reading() {
    client_.async_read(client_buffer_, [this](beast::error_code ec, std::size_t) {
      if (ec) {
        client_error_ = ec;
        return;
      }
      const auto data = client_buffer_.cdata();
      const auto* bytes = static_cast<const std::uint8_t*>(data.data());
      received_.emplace_back(bytes, bytes + data.size());
      client_buffer_.consume(client_buffer_.size());
      start_reading();
    });
  }

  /// Runs the handlers until `done` or `timeout`; true when `done`.
  template <class Pred>
  bool run_until(Pred done, std::chrono::milliseconds timeout = std::chrono::milliseconds(4000)) {
    const auto deadline = SteadyClock::now() + timeout;
    while (!done() && SteadyClock::now() < deadline) {
      ioc_.restart();
      ioc_.run_for(std::chrono::milliseconds(5));
    }
    return done();
  }
  void run_for(std::chrono::milliseconds d) {
    run_until([] { return false; }, d);
  }

  /// Client side: sends one message and runs the handlers until it is written.
  void send_text(const std::string& text) { send(net::buffer(text), false); }
  void send_binary(const std::vector<std::uint8_t>& bytes) { send(net::buffer(bytes), true); }
  void send(net::const_buffer buffer, bool binary) {
    bool done = false;
    client_.binary(binary);
    client_.async_write(buffer, [&](beast::error_code ec, std::size_t) {
      EXPECT_FALSE(ec) << ec.message();
      done = true;
    });
    ASSERT_TRUE(run_until([&] { return done; }));
  }
  /// The text messages received so far whose JSON "type" is `type`.
  std::vector<std::string> received_of_type(std::string_view type) const {
    std::vector<std::string> out;
    const std::string key = "\"type\":\"" + std::string(type) + "\"";
    for (const auto& m : received_) {
      std::string text(m.begin(), m.end());
      if (text.find(key) != std::string::npos)
        out.push_back(std::move(text));
    }
    return out;
  }

  /// The session has finished (unregistered, gauge down) and its object is gone.
  bool ended(const std::weak_ptr<Session>& s) {
    return s.expired() && state_.session_count() == 0 && metrics_.connections.load() == 0;
  }

  // Outlive the io_context: handlers it destroys may still finish a session.
  Config config_;
  Metrics metrics_;
  Hub hub_{HubOptions{}, metrics_};
  SharedState state_{config_, hub_, metrics_};
  net::io_context ioc_;
  std::shared_ptr<SendWindow> window_ = std::make_shared<SendWindow>();
  websocket::stream<TestStream> client_{ioc_};
  beast::flat_buffer client_buffer_;
  std::vector<std::vector<std::uint8_t>> received_;
  beast::error_code client_error_;
};

// One frame in flight, at most one pending: a newer frame replaces the unsent one and counts as
// dropped; the one in flight still arrives whole.
TEST_F(AvatarSessionTest, FramesBehindAWaitingWriteReplaceEachOtherAndCountAsDropped) {
  const auto weak = open_session();
  start_reading();
  window_->bytes_left = 0;  // the peer stops reading
  auto session = weak.lock();
  session->send_frame(frame_of(1));
  session->send_frame(frame_of(2));
  session->send_frame(frame_of(3));
  run_until([&] { return window_->write_waiting(); });
  run_for(std::chrono::milliseconds(20));
  EXPECT_EQ(metrics_.frames_dropped.load(), 1u) << "frame 2 replaced by frame 3";
  EXPECT_EQ(metrics_.frames_sent.load(), 0u) << "frame 1 is still waiting";

  window_->open();  // the peer reads again
  ASSERT_TRUE(run_until([&] { return received_.size() == 2; }));
  run_for(std::chrono::milliseconds(20));
  ASSERT_EQ(received_.size(), 2u);
  EXPECT_EQ(received_[0], *frame_of(1));
  EXPECT_EQ(received_[1], *frame_of(3));
  EXPECT_EQ(metrics_.frames_sent.load(), 2u);
  EXPECT_EQ(metrics_.frames_dropped.load(), 1u);
  EXPECT_EQ(metrics_.closes.get("4101"), 0u);
  EXPECT_EQ(metrics_.connections.load(), 1);
}

// Control messages are never dropped: kMaxQueuedControls wait behind the one in flight, and the
// next one closes the session with 4101 slow consumer, which then ends within the close grace.
TEST_F(AvatarSessionTest, ControlMessagesBeyondTheQueueBoundCloseWithSlowConsumer) {
  const auto weak = open_session();
  window_->bytes_left = 0;
  auto session = weak.lock();
  const auto text = std::make_shared<const std::string>(R"({"type":"pong"})");
  for (std::size_t i = 0; i < Session::kMaxQueuedControls + 1; ++i)
    session->send_control(text);  // one in flight, the bound's worth queued
  run_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(window_->write_waiting());
  EXPECT_EQ(metrics_.closes.get("4101"), 0u) << "exactly the bound queued is still allowed";

  session->send_control(text);
  run_for(std::chrono::milliseconds(20));
  EXPECT_EQ(metrics_.closes.get("4101"), 1u);
  session.reset();
  // The peer never reads, so the closing handshake cannot finish: the connection is dropped
  // after kCloseGrace and the waiting write fails.
  EXPECT_TRUE(
      run_until([&] { return ended(weak); }, Session::kCloseGrace + std::chrono::seconds(1)));
  EXPECT_EQ(metrics_.closes.get("4101"), 1u);
  EXPECT_EQ(metrics_.frames_sent.load(), 0u);
}

// A write still waiting after stall_timeout_ms: the next frame closes with 4101 at once.
TEST_F(AvatarSessionTest, FrameAfterTheStallTimeoutClosesWithSlowConsumer) {
  config_.stall_timeout_ms = 100;
  const auto weak = open_session();
  window_->bytes_left = 0;
  auto session = weak.lock();
  session->send_frame(frame_of(1));
  run_for(std::chrono::milliseconds(30));
  session->send_frame(frame_of(2));  // before the deadline: pending, no close
  run_for(std::chrono::milliseconds(10));
  EXPECT_EQ(metrics_.closes.get("4101"), 0u);

  run_for(std::chrono::milliseconds(100));  // now past the deadline
  session->send_frame(frame_of(3));
  run_for(std::chrono::milliseconds(10));
  EXPECT_EQ(metrics_.closes.get("4101"), 1u);
  EXPECT_EQ(metrics_.frames_dropped.load(), 0u) << "frame 3 was refused, not queued";
  session.reset();
  EXPECT_TRUE(
      run_until([&] { return ended(weak); }, Session::kCloseGrace + std::chrono::seconds(1)));
  EXPECT_EQ(metrics_.frames_sent.load(), 0u);
}

// With no further traffic the once-a-second watch notices the stalled write.
TEST_F(AvatarSessionTest, StalledWriteWithNoFurtherTrafficClosesWithinASecond) {
  config_.stall_timeout_ms = 100;
  const auto weak = open_session();
  window_->bytes_left = 0;
  weak.lock()->send_frame(frame_of(1));
  EXPECT_TRUE(
      run_until([&] { return metrics_.closes.get("4101") == 1; }, std::chrono::milliseconds(2500)));
  EXPECT_TRUE(
      run_until([&] { return ended(weak); }, Session::kCloseGrace + std::chrono::seconds(1)));
  EXPECT_EQ(metrics_.closes.get("4101"), 1u);
  EXPECT_EQ(metrics_.frames_sent.load(), 0u);
}

// The server closes (shutdown, 1001) while a frame is being written: nothing more is queued,
// the session ends, and the aborted frame is not counted as sent.
TEST_F(AvatarSessionTest, ServerCloseDuringAWriteEndsTheSession) {
  const auto weak = open_session();
  window_->bytes_left = 0;
  auto session = weak.lock();
  session->send_frame(frame_of(1));
  run_until([&] { return window_->write_waiting(); });
  session->shutdown_close();
  session->send_frame(frame_of(2));  // after the close: ignored
  session.reset();
  run_for(std::chrono::milliseconds(20));
  EXPECT_EQ(metrics_.closes.get("1001"), 1u);
  EXPECT_TRUE(
      run_until([&] { return ended(weak); }, Session::kCloseGrace + std::chrono::seconds(1)));
  EXPECT_EQ(metrics_.frames_sent.load(), 0u);
  EXPECT_EQ(metrics_.frames_dropped.load(), 0u);
  EXPECT_EQ(metrics_.closes.get("1001"), 1u);
}

// The peer vanishes halfway through a frame: the read fails first (an abnormal close, counted
// once), then the rest of the write fails with a reset; the session finishes once, so the gauge
// returns to 0 and not below.
TEST_F(AvatarSessionTest, PeerGoneDuringAWriteFinishesOnceWithAnAbnormalClose) {
  const auto weak = open_session();
  window_->bytes_left = 50;  // a quarter of the frame fits
  weak.lock()->send_frame(frame_of(1));
  run_until([&] { return window_->write_waiting(); });
  client_.next_layer().close();
  run_for(std::chrono::milliseconds(20));
  EXPECT_EQ(metrics_.closes.get("abnormal"), 1u);
  EXPECT_EQ(metrics_.connections.load(), 0);
  EXPECT_FALSE(weak.expired()) << "the write still holds the session";

  window_->resume(net::error::connection_reset);  // the kernel reports the reset on the write
  EXPECT_TRUE(run_until([&] { return ended(weak); }));
  EXPECT_EQ(metrics_.connections.load(), 0);
  EXPECT_EQ(metrics_.frames_sent.load(), 0u);
  EXPECT_EQ(metrics_.closes.get("abnormal"), 1u);
}

// The peer vanishes just as the once-a-second watch fires: its handler is already queued when the
// failed read finishes the session, so cancelling the timer no longer stops it. It must not
// re-arm the watch (which would keep the finished session, and its socket, alive forever: the
// reconnect storm of tests/server/faults found the descriptors leaking this way).
TEST_F(AvatarSessionTest, PeerGoneAsTheWatchFiresStillEndsTheSession) {
  const auto weak = open_session();
  start_reading();
  send_text(kJoin);
  run_for(std::chrono::milliseconds(20));
  // Let the watch's deadline pass without running it, then lose the peer: the next run finds
  // both the timer and the failed read ready.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  client_.next_layer().close();
  EXPECT_TRUE(run_until([&] { return ended(weak); }, std::chrono::milliseconds(3000)));
  EXPECT_EQ(metrics_.closes.get("abnormal"), 1u);
  EXPECT_EQ(metrics_.connections.load(), 0);
}

// protocol.md §3: a second join is an error that ends the session with 4006 (already_joined),
// counted under the control messages refused.
TEST_F(AvatarSessionTest, SecondJoinGetsAlreadyJoinedAndClosesWith4006) {
  const auto weak = open_session();
  start_reading();
  send_text(kJoin);
  run_for(std::chrono::milliseconds(20));
  EXPECT_EQ(metrics_.closes.get("4006"), 0u) << "the first join is accepted";
  send_text(kJoin);
  ASSERT_TRUE(run_until([&] { return client_error_ == websocket::error::closed; }));
  EXPECT_EQ(client_.reason().code, 4006);
  const auto errors = received_of_type("error");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find(R"("code":"already_joined")"), std::string::npos) << errors[0];
  EXPECT_EQ(metrics_.closes.get("4006"), 1u);
  EXPECT_EQ(metrics_.controls_rejected.get("already_joined"), 1u);
  EXPECT_TRUE(run_until([&] { return ended(weak); }));
}

// protocol.md §1, "The room in the URL": a proxy routed the connection by ?room=, so a join for
// another room is refused with room_mismatch and closed with 4008; the avatar never joins.
TEST_F(AvatarSessionTest, JoinForAnotherRoomThanTheUrlsGetsRoomMismatchAndClosesWith4008) {
  const auto weak = open_session("attic");
  start_reading();
  send_text(kJoin);  // room "lobby"
  ASSERT_TRUE(run_until([&] { return client_error_ == websocket::error::closed; }));
  EXPECT_EQ(client_.reason().code, 4008);
  const auto errors = received_of_type("error");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find(R"("code":"room_mismatch")"), std::string::npos) << errors[0];
  EXPECT_EQ(metrics_.controls_rejected.get("room_mismatch"), 1u);
  EXPECT_EQ(metrics_.closes.get("4008"), 1u);
  EXPECT_TRUE(run_until([&] { return ended(weak); }));
}

TEST_F(AvatarSessionTest, JoinForTheUrlsRoomIsAccepted) {
  const auto weak = open_session("lobby");
  start_reading();
  send_text(kJoin);
  run_for(std::chrono::milliseconds(50));
  EXPECT_TRUE(received_of_type("error").empty());
  EXPECT_EQ(metrics_.controls_rejected.get("room_mismatch"), 0u);
  EXPECT_EQ(metrics_.closes.get("4008"), 0u);
  EXPECT_FALSE(weak.expired()) << "the session stays open";
}

// Shutdown (SIGTERM) closes with 1001 and a reason that tells the client to come back.
TEST_F(AvatarSessionTest, ShutdownClosesWith1001AndAReasonToReconnect) {
  const auto weak = open_session();
  start_reading();
  send_text(kJoin);
  run_for(std::chrono::milliseconds(20));
  weak.lock()->shutdown_close();
  ASSERT_TRUE(run_until([&] { return client_error_ == websocket::error::closed; }));
  EXPECT_EQ(client_.reason().code, 1001);
  const std::string reason(client_.reason().reason.data(), client_.reason().reason.size());
  EXPECT_EQ(reason, Session::kDrainReason);
  EXPECT_NE(reason.find("reconnect"), std::string::npos);
  EXPECT_TRUE(run_until([&] { return ended(weak); }));
}

// protocol.md §8: control messages have their own budget. A ping flood uses up the control
// bucket (rate_limited, counted under controls) while poses keep their full burst.
TEST_F(AvatarSessionTest, PingsSpendTheControlBudgetAndNeverThePoseBudget) {
  config_.control_rate_hz = 10;
  config_.control_burst = 20;
  config_.pose_rate_hz = 120;
  config_.pose_burst = 30;
  const auto weak = open_session();
  start_reading();
  send_text(kJoin);  // the control bucket's first token
  for (int i = 0; i < 40; ++i)
    send_text(R"({"type":"ping","t":1.5})");
  run_for(std::chrono::milliseconds(20));
  const auto dropped = metrics_.controls_rejected.get("rate_limited");
  // 41 control messages against a burst of 20: 21 dropped, fewer by the tokens the bucket
  // refilled (10/s) while the in-memory writes ran, which on a loaded machine may take 0.5 s.
  EXPECT_LE(dropped, 21u);
  EXPECT_GE(dropped, 15u);
  EXPECT_EQ(received_of_type("pong").size(), 40u - dropped);
  ASSERT_EQ(received_of_type("error").size(), 1u) << "one rate_limited error per second";
  EXPECT_NE(received_of_type("error")[0].find("control message rate limit"), std::string::npos);

  for (std::uint32_t seq = 1; seq <= 30; ++seq)
    send_binary(standing_pose(seq));
  run_for(std::chrono::milliseconds(20));
  EXPECT_EQ(metrics_.poses_accepted.load(), 30u) << "the pings left the pose burst untouched";
  EXPECT_EQ(metrics_.poses_rejected.get("rate_limited"), 0u);
  EXPECT_EQ(metrics_.closes.get("4100"), 0u);
  EXPECT_FALSE(weak.expired());
}

// RFC 6455 §8.1: a text message that is not UTF-8 fails the connection with 1007 before any JSON
// decoding (protocol.md §3); the close is counted under its code, not as an abnormal loss.
TEST_F(AvatarSessionTest, InvalidUtf8TextClosesWith1007AndIsCounted) {
  const auto weak = open_session();
  start_reading();
  send_text(kJoin);
  send_text("{\"type\":\"ping\",\"t\":1,\"x\":\"\xff\"}");
  ASSERT_TRUE(run_until([&] { return client_error_ == websocket::error::closed; }));
  EXPECT_EQ(client_.reason().code, 1007);
  EXPECT_EQ(metrics_.closes.get("1007"), 1u);
  EXPECT_EQ(metrics_.closes.get("abnormal"), 0u);
  EXPECT_TRUE(run_until([&] { return ended(weak); }));
}

// Binary messages are poses (protocol.md §4, §6): binary garbage is a refused pose (bad_pose
// with the decode error's name, counted by reason), and 120 in a row close with 4007, never 4000.
TEST_F(AvatarSessionTest, BinaryGarbageIsABadPoseAndPersistentGarbageClosesWith4007) {
  config_.pose_rate_hz = 100000;  // the garbage arrives at once; the rate budget is not under test
  config_.pose_burst = 1000;
  const auto weak = open_session();
  start_reading();
  send_text(kJoin);
  const std::vector<std::uint8_t> garbage = {'h', 'e', 'l', 'l', 'o'};
  send_binary(garbage);
  run_for(std::chrono::milliseconds(20));
  const auto errors = received_of_type("error");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find(R"("code":"bad_pose","message":"bad_version")"), std::string::npos)
      << errors[0];
  EXPECT_EQ(metrics_.poses_rejected.get("bad_version"), 1u);
  for (int i = 1; i < PoseGuardLimits{}.max_consecutive_invalid; ++i)
    send_binary(garbage);
  ASSERT_TRUE(run_until([&] { return client_error_ == websocket::error::closed; }));
  EXPECT_EQ(client_.reason().code, 4007);
  EXPECT_EQ(metrics_.closes.get("4007"), 1u);
  EXPECT_EQ(metrics_.closes.get("4000"), 0u);
  EXPECT_EQ(metrics_.poses_rejected.get("bad_version"), 120u);
  EXPECT_TRUE(run_until([&] { return ended(weak); }));
}

}  // namespace
}  // namespace embody::server
