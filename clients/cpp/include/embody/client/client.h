// The game-client API: one connection to a room, run on its own network thread, reconnecting with
// exponential backoff, read from the game loop with poll() that never blocks.
//
//   embody::client::ClientOptions options;
//   options.url = "ws://127.0.0.1:8080/v1/avatar";
//   options.room = "lobby";
//   embody::client::Client client(options);   // throws std::invalid_argument for a bad URL
//   client.start();
//   while (running) {                          // the game loop
//     client.send_pose(pose);                  // non-blocking; seq assigned by the client
//     client.poll([&](const embody::client::Event& e) { ... });
//   }
//   client.stop();                             // leave + close, bounded by close_timeout
//
// Threads: start(), stop() and the destructor from one owning thread; send_*() and poll() from any
// thread. Callbacks given to poll() run on the thread calling poll(), never on the network thread.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "embody/client/backoff.h"
#include "embody/client/connection.h"
#include "embody/proto/messages.h"

namespace embody::client {

struct ClientOptions {
  std::string url = "ws://127.0.0.1:8080/v1/avatar";
  std::string room = "lobby";
  std::string name = "cpp-client";
  proto::BodyProfile profile;
  std::optional<std::string> token;  // join token (proto/token.h), sent in the join
  std::string origin;                // Origin header; empty: none
  bool reconnect = true;             // after a close that should_reconnect() allows
  BackoffOptions backoff;
  std::uint64_t backoff_seed = 0;  // 0: from the clock (jitter differs between clients)
  std::chrono::milliseconds connect_timeout{5000};
  std::chrono::milliseconds close_timeout{2000};  // stop() waits at most this for the close
  // Frames not yet polled beyond this many are dropped, oldest first (counted in stats). Control
  // events are never dropped below max_queued_events.
  std::size_t max_queued_frames = 8;
  std::size_t max_queued_events = 4096;
  std::size_t max_queued_writes = 16;  // outgoing; the oldest pose is replaced beyond it
  TlsOptions tls;
};

enum class ClientState : std::uint8_t {
  kStopped = 0,     // not started, or stopped
  kConnecting,      // resolving, connecting, handshaking
  kJoining,         // WebSocket open, join sent, waiting for the welcome
  kJoined,          // welcome received: poses are sent
  kWaitingToRetry,  // disconnected; the backoff timer runs
  kFailed,          // disconnected for good (a client error, or reconnect off)
};
std::string_view to_string(ClientState state) noexcept;

// ---- Events (poll) ----
struct Connected {};  // the WebSocket opened and the join went out
struct FrameReceived {
  proto::Frame frame;
  std::size_t wire_bytes = 0;
  std::chrono::steady_clock::time_point received_at;
};
struct Disconnected {
  CloseInfo close;
  bool will_retry = false;
  std::chrono::milliseconds retry_in{0};
};
struct DecodeFailed {
  proto::DecodeError error = proto::DecodeError::kNone;
  bool binary = false;
};
using Event =
    std::variant<Connected, proto::WelcomeMessage, proto::AvatarJoinedMessage,
                 proto::AvatarUpdatedMessage, proto::AvatarLeftMessage, proto::ErrorMessage,
                 proto::PongMessage, FrameReceived, Disconnected, DecodeFailed>;

struct ClientStats {
  std::uint64_t frames_received = 0;
  std::uint64_t frames_dropped = 0;  // queued for poll() but replaced by newer ones
  std::uint64_t poses_sent = 0;      // accepted by send_pose() (queued for the network)
  std::uint64_t poses_dropped = 0;   // refused (not joined, invalid) or replaced in the queue
  std::uint64_t connects = 0;        // WebSocket opens
  std::uint64_t joins = 0;           // welcomes
  std::uint64_t bytes_sent = 0;      // payload bytes of the connections that have closed
  std::uint64_t bytes_received = 0;  // (the open one's are added when it closes)
};

class Client {
 public:
  explicit Client(ClientOptions options);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  void start();  // spawns the network thread and connects; once
  void stop();   // leave + close 1000, at most close_timeout; joins the thread; idempotent

  // Sends a pose when joined: assigns `seq` (returned; frames echo it as last_seq) and, when
  // client_time_s is 0, the client's clock. Returns 0 when dropped (not joined, or the encoder
  // refused it: NaN, non-unit quaternion, out of range).
  std::uint32_t send_pose(proto::PoseMessage pose);
  bool send_calibrate(const proto::CalibrateMessage& message);
  bool send_ping();

  // Moves the queued events into `out` (appending); returns how many. Never blocks for long: it
  // takes one mutex the network thread holds only to push.
  std::size_t poll(std::vector<Event>& out);
  // Calls on_event(const Event&) for each queued event, on this thread.
  template <typename F>
  std::size_t poll(F&& on_event) {
    scratch_.clear();
    const std::size_t n = poll(scratch_);
    for (const Event& e : scratch_)
      on_event(e);
    scratch_.clear();
    return n;
  }

  ClientState state() const noexcept { return state_.load(std::memory_order_acquire); }
  std::uint16_t avatar_id() const noexcept { return avatar_id_.load(std::memory_order_acquire); }
  std::uint32_t tick_rate_hz() const noexcept { return tick_rate_hz_.load(); }
  // How often to send a pose: one tick of the welcome's tick_rate_hz (1/60 s before the first
  // welcome). The server solves each avatar once a tick from its latest pose, so a pose that a
  // later one replaces before the tick is work for nothing on both ends. A VR client may send at
  // its display rate instead (72, 90, 120 Hz: within proto::kMaxPoseRateHz).
  std::chrono::nanoseconds pose_period() const noexcept {
    const std::uint32_t hz = tick_rate_hz();
    return std::chrono::nanoseconds(1'000'000'000 / (hz != 0 ? hz : 60));
  }
  ClientStats stats() const;
  // Seconds on the client's clock (steady, from construction); what send_pose puts in poses.
  double now_s() const;

 private:
  class Impl;
  std::shared_ptr<Impl> impl_;
  std::vector<Event> scratch_;
  std::atomic<ClientState> state_{ClientState::kStopped};
  std::atomic<std::uint16_t> avatar_id_{0};
  std::atomic<std::uint32_t> tick_rate_hz_{0};
  std::atomic<std::uint32_t> next_seq_{0};
  friend class Impl;
};

}  // namespace embody::client
