#include "embody/client/client.h"

#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>

#include "embody/proto/binary.h"
#include "embody/proto/text.h"

namespace embody::client {

namespace asio = boost::asio;

std::string_view to_string(ClientState state) noexcept {
  switch (state) {
    case ClientState::kStopped:
      return "stopped";
    case ClientState::kConnecting:
      return "connecting";
    case ClientState::kJoining:
      return "joining";
    case ClientState::kJoined:
      return "joined";
    case ClientState::kWaitingToRetry:
      return "waiting_to_retry";
    case ClientState::kFailed:
      return "failed";
  }
  return "unknown";
}

class Client::Impl final : public ConnectionHandler {
 public:
  Impl(Client& owner, ClientOptions options, Url url)
      : owner_(owner),
        options_(std::move(options)),
        url_(std::move(url)),
        work_(asio::make_work_guard(io_)),
        retry_timer_(io_),
        stop_timer_(io_),
        backoff_(options_.backoff,
                 options_.backoff_seed != 0
                     ? options_.backoff_seed
                     : static_cast<std::uint64_t>(
                           std::chrono::steady_clock::now().time_since_epoch().count())),
        epoch_(std::chrono::steady_clock::now()) {}

  void start() {
    thread_ = std::thread([this] {
      asio::post(io_, [this] { connect(); });
      io_.run();
    });
  }

  void stop() {
    if (!thread_.joinable())
      return;
    asio::post(io_, [this] {
      stopping_ = true;
      retry_timer_.cancel();
      work_.reset();
      if (connection_) {
        if (connection_->is_open())
          connection_->send_text(proto::to_text(proto::LeaveMessage{}));
        connection_->close(proto::CloseCode::kNormal);
        stop_timer_.expires_after(options_.close_timeout);
        stop_timer_.async_wait([this](const boost::system::error_code& ec) {
          if (!ec && connection_)
            connection_->abort();
        });
      }
    });
    thread_.join();
    set_state(ClientState::kStopped);
  }

  // ---- network thread ----
  void connect() {
    if (stopping_)
      return;
    ConnectionOptions c;
    c.url = url_;
    c.join.room = options_.room;
    c.join.name = options_.name;
    c.join.token = options_.token;
    c.join.profile = options_.profile;
    c.origin = options_.origin;
    c.connect_timeout = options_.connect_timeout;
    c.max_queued_writes = options_.max_queued_writes;
    c.tls = options_.tls;
    set_state(ClientState::kConnecting);
    connection_ = Connection::create(io_, std::move(c), *this);
    connection_->start();
  }

  void on_open() override {
    ++connects_;
    set_state(ClientState::kJoining);
    push(Connected{});
  }

  void on_message(const proto::ServerMessage& message) override {
    if (const auto* welcome = std::get_if<proto::WelcomeMessage>(&message)) {
      ++joins_;
      owner_.avatar_id_.store(welcome->avatar_id, std::memory_order_release);
      owner_.tick_rate_hz_.store(welcome->tick_rate_hz);
      backoff_.reset();
      set_state(ClientState::kJoined);
    }
    std::visit([this](const auto& m) { push(m); }, message);
  }

  void on_frame(const proto::Frame& frame, std::size_t wire_bytes) override {
    ++frames_received_;
    push(FrameReceived{frame, wire_bytes, std::chrono::steady_clock::now()});
  }

  void on_decode_error(proto::DecodeError error, bool binary) override {
    push(DecodeFailed{error, binary});
  }

  void on_closed(const CloseInfo& info) override {
    const ConnectionStats& s = connection_->stats();
    closed_bytes_sent_ += s.bytes_sent;
    closed_bytes_received_ += s.bytes_received;
    closed_writes_dropped_ += s.writes_dropped;
    connection_.reset();
    owner_.avatar_id_.store(0, std::memory_order_release);
    stop_timer_.cancel();
    Disconnected d{info, false, std::chrono::milliseconds(0)};
    if (!stopping_ && options_.reconnect && should_reconnect(info)) {
      d.will_retry = true;
      d.retry_in = backoff_.next();
      set_state(ClientState::kWaitingToRetry);
      retry_timer_.expires_after(d.retry_in);
      retry_timer_.async_wait([this](const boost::system::error_code& ec) {
        if (!ec)
          connect();
      });
    } else {
      set_state(stopping_ ? ClientState::kStopped : ClientState::kFailed);
    }
    push(std::move(d));
  }

  // ---- any thread ----
  void post_binary(const std::array<std::uint8_t, proto::kPoseBinaryBytes>& bytes) {
    asio::post(io_, [this, bytes] {
      if (!connection_) {
        ++poses_dropped_;
        return;
      }
      const SendResult r = connection_->send_binary(bytes, true);
      if (r != SendResult::kQueued)
        ++poses_dropped_;
    });
  }

  bool post_text(std::string text) {
    if (text.empty())
      return false;
    asio::post(io_, [this, t = std::move(text)]() mutable {
      if (connection_)
        connection_->send_text(std::move(t));
    });
    return true;
  }

  std::size_t take(std::vector<Event>& out) {
    std::lock_guard lock(mutex_);
    const std::size_t n = events_.size();
    for (Event& e : events_)
      out.push_back(std::move(e));
    events_.clear();
    queued_frames_ = 0;
    return n;
  }

  ClientStats stats() const {
    ClientStats s;
    s.frames_received = frames_received_.load();
    s.frames_dropped = frames_dropped_.load();
    s.poses_sent = poses_sent_.load();
    s.poses_dropped = poses_dropped_.load();
    s.connects = connects_.load();
    s.joins = joins_.load();
    s.bytes_sent = closed_bytes_sent_.load();
    s.bytes_received = closed_bytes_received_.load();
    return s;
  }

  double now_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_).count();
  }

  std::atomic<std::uint64_t> poses_sent_{0};
  std::atomic<std::uint64_t> poses_dropped_{0};

 private:
  void set_state(ClientState s) { owner_.state_.store(s, std::memory_order_release); }

  template <typename E>
  void push(E&& event) {
    std::lock_guard lock(mutex_);
    if constexpr (std::is_same_v<std::decay_t<E>, FrameReceived>) {
      if (queued_frames_ >= options_.max_queued_frames) {
        for (auto it = events_.begin(); it != events_.end(); ++it) {
          if (std::holds_alternative<FrameReceived>(*it)) {
            events_.erase(it);
            --queued_frames_;
            ++frames_dropped_;
            break;
          }
        }
      }
      ++queued_frames_;
    } else if (events_.size() >= options_.max_queued_events) {
      events_.pop_front();
    }
    events_.emplace_back(std::forward<E>(event));
  }

  Client& owner_;
  ClientOptions options_;
  Url url_;
  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> work_;
  asio::steady_timer retry_timer_;
  asio::steady_timer stop_timer_;
  Backoff backoff_;
  const std::chrono::steady_clock::time_point epoch_;
  std::thread thread_;
  std::shared_ptr<Connection> connection_;  // network thread only
  bool stopping_ = false;                   // network thread only

  mutable std::mutex mutex_;
  std::deque<Event> events_;
  std::size_t queued_frames_ = 0;

  std::atomic<std::uint64_t> frames_received_{0};
  std::atomic<std::uint64_t> frames_dropped_{0};
  std::atomic<std::uint64_t> connects_{0};
  std::atomic<std::uint64_t> joins_{0};
  std::atomic<std::uint64_t> closed_bytes_sent_{0};
  std::atomic<std::uint64_t> closed_bytes_received_{0};
  std::atomic<std::uint64_t> closed_writes_dropped_{0};
};

Client::Client(ClientOptions options) {
  std::string error;
  auto url = parse_url(options.url, &error);
  if (!url)
    throw std::invalid_argument(error);
  impl_ = std::make_shared<Impl>(*this, std::move(options), std::move(*url));
}

Client::~Client() {
  stop();
}

void Client::start() {
  if (state() != ClientState::kStopped)
    return;
  state_.store(ClientState::kConnecting);
  impl_->start();
}

void Client::stop() {
  impl_->stop();
}

std::uint32_t Client::send_pose(proto::PoseMessage pose) {
  if (state() != ClientState::kJoined) {
    ++impl_->poses_dropped_;
    return 0;
  }
  pose.seq = next_seq_.fetch_add(1) + 1;
  if (pose.client_time_s == 0.0)
    pose.client_time_s = now_s();
  std::array<std::uint8_t, proto::kPoseBinaryBytes> bytes{};
  if (!proto::encode_pose_binary(pose, bytes).ok()) {
    ++impl_->poses_dropped_;
    return 0;
  }
  ++impl_->poses_sent_;
  impl_->post_binary(bytes);
  return pose.seq;
}

bool Client::send_calibrate(const proto::CalibrateMessage& message) {
  if (state() != ClientState::kJoined)
    return false;
  return impl_->post_text(proto::to_text(message));
}

bool Client::send_ping() {
  if (state() != ClientState::kJoined && state() != ClientState::kJoining)
    return false;
  return impl_->post_text(proto::to_text(proto::PingMessage{now_s()}));
}

std::size_t Client::poll(std::vector<Event>& out) {
  return impl_->take(out);
}

ClientStats Client::stats() const {
  return impl_->stats();
}

double Client::now_s() const {
  return impl_->now_s();
}

}  // namespace embody::client
