// embody-loadgen: many simulated users against one embody-server, in one process (see --help and
// docs/performance.md). Each io thread owns a shard of users; everything a user touches runs on
// its shard's thread, so no user state is shared between threads. Poses are paced by one timer
// per shard that visits 1/16 of the shard's users per step, so sends are spread over the period.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>
#include <nlohmann/json.hpp>

#include "embody/client/connection.h"
#include "embody/client/url.h"
#include "embody/proto/binary.h"
#include "embody/proto/text.h"
#include "embody/replay/mocap_track.h"
#include "options.h"
#include "stats.h"

namespace embody::loadgen {
namespace {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;
using client::CloseInfo;
using client::Connection;
using client::ConnectionHandler;

constexpr std::size_t kPhases = 16;  // pacing groups per shard
// With --rate tick, users pace at this rate (the server's default tick) until a welcome says.
constexpr double kAssumedTickHz = 60.0;
constexpr std::size_t kSendRing = 256;  // remembered send times per user (seq & 255)
constexpr std::int64_t kChurnRejoinUs = 200'000;

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) {
  g_interrupted = 1;
}

enum class Role : std::uint8_t { kHealthy = 0, kStalled, kChurn, kInvalid };
constexpr std::array<const char*, 4> kRoleNames = {"healthy", "stalled", "churn", "invalid"};
constexpr std::size_t kRoles = kRoleNames.size();

struct Plan {
  Options options;
  client::Url url;
  Clock::time_point t0;
  std::int64_t window_start_us = 0;
  std::int64_t window_end_us = 0;
  std::vector<std::shared_ptr<const replay::MocapClip>> clips;
  std::int64_t now_us() const {
    return std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0).count();
  }
  bool in_window(std::int64_t t_us) const {
    return t_us >= window_start_us && t_us < window_end_us;
  }
};

struct Shard;

// One simulated user: a connection and its measurements. Shard thread only.
class User final : public ConnectionHandler {
 public:
  User(Shard& shard, const Plan& plan, int index, Role role, int room, int index_in_room,
       std::int64_t connect_at_us);

  void connect(std::int64_t now_us);
  void step(std::int64_t now_us);  // one pacing visit: maybe send, maybe churn/rejoin
  void close_now();

  void on_open() override;
  void on_message(const proto::ServerMessage& message) override;
  void on_frame_bytes(std::span<const std::uint8_t> bytes) override;
  void on_frame(const proto::Frame& frame, std::size_t wire_bytes) override;
  void on_decode_error(proto::DecodeError error, bool binary) override;
  void on_closed(const CloseInfo& info) override;

  const int index;
  const Role role;
  const int room;
  const std::int64_t connect_at_us;

  // Results.
  LatencyHistogram latency{100, 2000};  // 100 µs buckets to 200 ms
  std::uint64_t frames_in_window = 0;
  std::uint64_t frames_missed = 0;  // tick gaps while measuring
  std::uint64_t frames_out_of_order = 0;
  std::uint64_t frames_total = 0;
  std::uint64_t frame_bytes_window = 0;
  std::uint64_t avatars_in_frames_window = 0;
  std::uint64_t bytes_up_window = 0;
  std::uint64_t bytes_down_window = 0;
  std::uint64_t bytes_up_total = 0;
  std::uint64_t bytes_down_total = 0;
  std::uint64_t poses_sent = 0;
  std::uint64_t poses_in_window = 0;  // valid and invalid, sent while measuring
  std::uint64_t invalid_sent = 0;
  std::uint64_t connects = 0;
  std::uint64_t connect_errors = 0;
  std::uint64_t join_errors = 0;
  std::uint64_t disconnects = 0;  // closes we did not ask for
  std::uint64_t churn_cycles = 0;
  std::uint64_t server_errors = 0;
  std::uint64_t decode_errors = 0;
  bool ever_joined = false;
  bool joined_whole_window = false;
  std::uint32_t tick_rate_hz = 0;

 private:
  void send_pose(std::int64_t now_us);
  void add_close_code(std::uint16_t code);

  Shard& shard_;
  const Plan& plan_;
  replay::MocapTrack track_;
  std::string room_name_;
  std::string name_;
  std::shared_ptr<Connection> connection_;
  bool open_ = false;
  bool joined_ = false;
  bool closing_by_us_ = false;
  std::uint16_t avatar_id_ = 0;
  std::uint32_t seq_ = 0;
  std::uint32_t last_measured_seq_ = 0;
  std::array<std::int64_t, kSendRing> sent_us_{};
  std::uint32_t last_tick_ = 0;
  bool have_tick_ = false;
  std::int64_t joined_at_us_ = -1;
  std::int64_t next_churn_us_ = -1;
  std::int64_t reconnect_at_us_ = -1;
  std::uint64_t rng_;
};

struct Shard {
  explicit Shard(const Plan& p) : plan(p), pacer(io), work(asio::make_work_guard(io)) {
    for (auto& h : latency)
      h = LatencyHistogram(10, 50000);  // 10 µs buckets to 500 ms
  }
  const Plan& plan;
  asio::io_context io{1};  // run by exactly one thread
  asio::steady_timer pacer;
  asio::executor_work_guard<asio::io_context::executor_type> work;
  std::vector<std::unique_ptr<User>> users;  // sorted by connect time
  std::size_t next_connect = 0;
  std::uint64_t step_index = 0;
  std::chrono::nanoseconds step_period{0};
  Clock::time_point next_step;
  Clock::time_point started;
  std::uint64_t late_steps = 0;    // pacing steps skipped because a whole period was missed
  std::uint64_t steps_before = 0;  // pacing steps taken before the last change of rate
  double paced_hz = 0.0;           // poses per second per user now
  bool stopping = false;
  std::array<LatencyHistogram, kRoles> latency{LatencyHistogram(10, 1), LatencyHistogram(10, 1),
                                               LatencyHistogram(10, 1), LatencyHistogram(10, 1)};
  // The server encodes each room's frame once and sends the same bytes to every member, so a
  // shard decodes (with proto::decode_frame) once per room and tick and lets the other members
  // reuse the result when their bytes are identical. Keeps the load generator's CPU small.
  // Slots by tick (mod 64), because members of a room read their frames at different times: with
  // only the last few frames kept, a load generator that fell a few ticks behind missed the cache,
  // decoded more, and fell further behind.
  struct RoomFrame {
    std::vector<std::uint8_t> bytes;
    proto::Frame frame;
    bool valid = false;
  };
  static constexpr std::size_t kRoomFrameCache = 64;
  struct RoomCache {
    std::array<RoomFrame, kRoomFrameCache> entries;
  };
  std::vector<RoomCache> room_frames;  // by room index
  std::uint64_t frame_decodes = 0;
  std::uint64_t frame_reuses = 0;
  std::map<std::uint16_t, std::uint64_t> closes;  // by code (not ours)
  std::map<std::string, std::uint64_t> errors;    // error messages by code name
  std::atomic<int> live{0};                       // connections not yet closed
  std::atomic<int> open{0};
  std::atomic<int> joined{0};
  std::atomic<std::uint64_t> frames{0};

  void start() {
    pace_at(plan.options.rate_hz > 0.0 ? plan.options.rate_hz : kAssumedTickHz);
    next_step = started;
    schedule();
  }

  // Pacing at hz from now on: the clock the steps are due by restarts, the counts carry on.
  void pace_at(double hz) {
    paced_hz = hz;
    step_period = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(1.0 / (hz * kPhases)));
    started = Clock::now();
    steps_before += step_index;
    step_index = 0;
  }

  // With --rate tick, the first welcome's tick rate replaces the assumed one.
  void follow_tick_rate(std::uint32_t tick_hz) {
    if (plan.options.rate_hz == 0.0 && tick_hz > 0 && static_cast<double>(tick_hz) != paced_hz)
      pace_at(static_cast<double>(tick_hz));
  }

  void schedule() {
    next_step += step_period;
    const auto now = Clock::now();
    if (next_step < now)
      next_step = now;  // late: step() catches up by time, not by count
    pacer.expires_at(next_step);
    pacer.async_wait([this](const boost::system::error_code& ec) {
      if (!ec && !stopping)
        step();
    });
  }

  // Visits every phase group that is due by the clock (normally one; all of them after a stall
  // of a whole period), so a busy thread sends late rather than never.
  void step() {
    const std::int64_t now_us = plan.now_us();
    while (next_connect < users.size() && users[next_connect]->connect_at_us <= now_us) {
      users[next_connect++]->connect(now_us);
    }
    const auto due = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - started).count() /
        step_period.count());
    std::uint64_t visits = 0;
    while (step_index <= due && visits < kPhases) {
      const std::size_t phase = step_index++ % kPhases;
      for (std::size_t i = phase; i < next_connect; i += kPhases)
        users[i]->step(now_us);
      ++visits;
    }
    if (step_index <= due) {
      late_steps += due + 1 - step_index;
      step_index = due + 1;  // more than a whole period behind: skip, each user sent once
    }
    schedule();
  }

  void shutdown() {
    stopping = true;
    pacer.cancel();
    for (auto& u : users)
      u->close_now();
    work.reset();
  }
};

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

User::User(Shard& shard, const Plan& plan, int index_, Role role_, int room_, int index_in_room,
           std::int64_t connect_at)
    : index(index_),
      role(role_),
      room(room_),
      connect_at_us(connect_at),
      shard_(shard),
      plan_(plan),
      track_(
          plan.clips[static_cast<std::size_t>(index_) % plan.clips.size()],
          replay::TrackOptions{
              std::fmod(
                  1.7 * index_,
                  plan.clips[static_cast<std::size_t>(index_) % plan.clips.size()]->duration_s()),
              1.0, true,
              replay::grid_offset(static_cast<std::size_t>(index_in_room),
                                  static_cast<std::size_t>(plan.options.room_size),
                                  plan.options.spread_m)}),
      room_name_(plan.options.room_prefix + "-" + std::to_string(room_)),
      name_(std::string(kRoleNames[static_cast<std::size_t>(role_)]) + "-" +
            std::to_string(index_)),
      rng_(mix(plan.options.seed * 1000003u + static_cast<std::uint64_t>(index_))) {}

void User::connect(std::int64_t now_us) {
  client::ConnectionOptions c;
  c.url = plan_.url;
  c.join.room = room_name_;
  c.join.name = name_;
  c.join.profile.mass_kg = 60.f + static_cast<float>(index % 30);
  c.connect_timeout = std::chrono::milliseconds(5000);
  c.max_queued_writes = 16;
  c.read = role != Role::kStalled;
  c.decode_frames = false;  // on_frame_bytes decodes through the shard's per-room cache
  c.fast_masking = true;    // a load tool: Beast's cheap masking generator is enough
  c.idle_timeout = std::chrono::seconds(0);  // the run's hard bound ends everything anyway
  c.tls.verify_peer = false;                 // load tests target our own servers
  open_ = joined_ = closing_by_us_ = false;
  have_tick_ = false;
  last_measured_seq_ = seq_;
  reconnect_at_us_ = -1;
  joined_at_us_ = -1;
  (void)now_us;
  connection_ = Connection::create(shard_.io, std::move(c), *this);
  shard_.live.fetch_add(1, std::memory_order_relaxed);
  connection_->start();
}

void User::close_now() {
  reconnect_at_us_ = -1;
  if (joined_ && joined_at_us_ >= 0 && joined_at_us_ <= plan_.window_start_us) {
    joined_whole_window = true;
  }
  if (connection_) {
    closing_by_us_ = true;
    connection_->close(proto::CloseCode::kNormal);
  }
}

void User::step(std::int64_t now_us) {
  if (!connection_) {
    if (reconnect_at_us_ >= 0 && now_us >= reconnect_at_us_ && !shard_.stopping)
      connect(now_us);
    return;
  }
  if (role == Role::kChurn && joined_ && next_churn_us_ >= 0 && now_us >= next_churn_us_) {
    ++churn_cycles;
    closing_by_us_ = true;
    reconnect_at_us_ = now_us + kChurnRejoinUs;
    connection_->close(proto::CloseCode::kNormal);
    return;
  }
  const bool may_send = role == Role::kStalled ? open_ : joined_;
  if (may_send && now_us < plan_.window_end_us)
    send_pose(now_us);
}

void User::send_pose(std::int64_t now_us) {
  proto::PoseMessage pose = track_.sample(static_cast<double>(now_us) * 1e-6);
  pose.seq = ++seq_;
  pose.client_time_s = static_cast<double>(now_us) * 1e-6;
  sent_us_[pose.seq % kSendRing] = now_us;
  std::size_t bytes = proto::kPoseBinaryBytes;
  if (role == Role::kInvalid && (pose.seq % 2) == 0) {
    ++invalid_sent;
    std::array<std::uint8_t, proto::kPoseBinaryBytes> buffer{};
    (void)proto::encode_pose_binary(pose, buffer);
    switch ((pose.seq / 2) % 3) {
      case 0:  // truncated
        bytes = buffer.size() - 1;
        connection_->send_binary(std::span<const std::uint8_t>(buffer.data(), bytes), true);
        break;
      case 1:  // wrong version
        buffer[0] = static_cast<std::uint8_t>(proto::kProtocolVersion + 98);
        connection_->send_binary(buffer, true);
        break;
      default: {  // JSON pose with a non-unit quaternion
        pose.devices[1].orientation_ws = {0.f, 0.f, 0.f, 2.f};
        std::string text = proto::to_text(pose);
        if (text.empty()) {
          connection_->send_binary(std::span<const std::uint8_t>(buffer.data(), 10), true);
          bytes = 10;
        } else {
          bytes = text.size();
          connection_->send_text(std::move(text));
        }
      }
    }
  } else {
    connection_->send_pose(pose);
    ++poses_sent;
  }
  if (plan_.in_window(now_us)) {
    bytes_up_window += bytes;
    ++poses_in_window;
  }
}

void User::on_open() {
  open_ = true;
  ++connects;
  if (role == Role::kStalled)
    ever_joined = true;  // it never reads the welcome: count the open
  shard_.open.fetch_add(1, std::memory_order_relaxed);
}

void User::on_message(const proto::ServerMessage& message) {
  if (const auto* w = std::get_if<proto::WelcomeMessage>(&message)) {
    if (!joined_)
      shard_.joined.fetch_add(1, std::memory_order_relaxed);
    joined_ = true;
    ever_joined = true;
    avatar_id_ = w->avatar_id;
    tick_rate_hz = w->tick_rate_hz;
    shard_.follow_tick_rate(w->tick_rate_hz);
    const std::int64_t now = plan_.now_us();
    joined_at_us_ = now;
    if (role == Role::kChurn) {
      // Uniform in [0.5, 1.5] × the period so churners do not leave in lock step.
      rng_ = mix(rng_);
      const double f = 0.5 + static_cast<double>(rng_ >> 11) * (1.0 / 9007199254740992.0);
      next_churn_us_ = now + static_cast<std::int64_t>(plan_.options.churn_period_s * f * 1e6);
    }
  } else if (const auto* e = std::get_if<proto::ErrorMessage>(&message)) {
    ++server_errors;
    ++shard_.errors[std::string(proto::to_string(e->code))];
    if (!joined_ && e->code != proto::ErrorCode::kBadPose)
      ++join_errors;
  }
}

void User::on_frame_bytes(std::span<const std::uint8_t> bytes) {
  if (plan_.in_window(plan_.now_us()))
    bytes_down_window += bytes.size();
  if (shard_.room_frames.size() <= static_cast<std::size_t>(room))
    shard_.room_frames.resize(static_cast<std::size_t>(room) + 1);
  Shard::RoomCache& cache = shard_.room_frames[static_cast<std::size_t>(room)];
  // The tick (bytes 4..7 of the header) picks the slot; the whole byte string must match.
  const std::uint32_t tick_hint =
      bytes.size() >= proto::kFrameHeaderBytes
          ? static_cast<std::uint32_t>(bytes[4] | (bytes[5] << 8) | (bytes[6] << 16) |
                                       (static_cast<std::uint32_t>(bytes[7]) << 24))
          : 0;
  Shard::RoomFrame& slot = cache.entries[tick_hint % Shard::kRoomFrameCache];
  Shard::RoomFrame* hit = nullptr;
  if (slot.valid && slot.bytes.size() == bytes.size() &&
      std::equal(bytes.begin(), bytes.end(), slot.bytes.begin())) {
    hit = &slot;
  }
  if (hit == nullptr) {
    hit = &slot;
    hit->bytes.assign(bytes.begin(), bytes.end());
    const proto::DecodeError e = proto::decode_frame(bytes, hit->frame);
    hit->valid = e == proto::DecodeError::kNone;
    ++shard_.frame_decodes;
    if (!hit->valid) {
      on_decode_error(e, true);
      return;
    }
  } else {
    ++shard_.frame_reuses;
  }
  const Shard::RoomFrame& cached = *hit;
  on_frame(cached.frame, bytes.size());
}

void User::on_frame(const proto::Frame& frame, std::size_t wire_bytes) {
  const std::int64_t now = plan_.now_us();
  const bool measuring = plan_.in_window(now);
  ++frames_total;
  shard_.frames.fetch_add(1, std::memory_order_relaxed);
  const std::uint32_t tick = frame.header.tick;
  if (have_tick_) {
    if (tick > last_tick_ + 1 && measuring)
      frames_missed += tick - last_tick_ - 1;
    if (tick <= last_tick_)
      ++frames_out_of_order;
  }
  have_tick_ = true;
  last_tick_ = std::max(last_tick_, tick);
  if (measuring) {
    ++frames_in_window;
    frame_bytes_window += wire_bytes;
    avatars_in_frames_window += frame.avatars.size();
  }
  for (const proto::AvatarState& a : frame.avatars) {
    if (a.avatar_id != avatar_id_)
      continue;
    const std::uint32_t s = a.last_seq;
    if (s > last_measured_seq_ && s <= seq_ && seq_ - s < kSendRing) {
      const std::int64_t latency_us = now - sent_us_[s % kSendRing];
      if (measuring) {
        latency.add(latency_us);
        shard_.latency[static_cast<std::size_t>(role)].add(latency_us);
      }
      last_measured_seq_ = s;
    }
    break;
  }
}

void User::on_decode_error(proto::DecodeError, bool) {
  ++decode_errors;
}

void User::add_close_code(std::uint16_t code) {
  ++shard_.closes[code];
}

void User::on_closed(const CloseInfo& info) {
  const auto& s = connection_->stats();
  bytes_up_total += s.bytes_sent;
  bytes_down_total += s.bytes_received;
  const std::int64_t now = plan_.now_us();
  if (open_)
    shard_.open.fetch_sub(1, std::memory_order_relaxed);
  if (joined_) {
    shard_.joined.fetch_sub(1, std::memory_order_relaxed);
    if (joined_at_us_ >= 0 && joined_at_us_ <= plan_.window_start_us && now >= plan_.window_end_us)
      joined_whole_window = true;
  }
  if (!info.opened) {
    ++connect_errors;
  } else if (!joined_ && !closing_by_us_ && role != Role::kStalled) {
    ++join_errors;
  }
  if (!closing_by_us_) {
    ++disconnects;
    add_close_code(info.code);
  }
  open_ = joined_ = false;
  connection_.reset();
  shard_.live.fetch_sub(1, std::memory_order_relaxed);
  if (role == Role::kChurn && !shard_.stopping && reconnect_at_us_ < 0) {
    reconnect_at_us_ = now + kChurnRejoinUs;  // the server dropped a churner: rejoin anyway
  }
}

// ---- /metrics: a plain HTTP/1.0 GET (no Beast needed for one request) ----
std::string http_get(const std::string& url_text, std::string& error) {
  std::string host, port = "80", target = "/";
  std::string rest;
  if (url_text.rfind("http://", 0) != 0) {
    error = "metrics URL must be http://";
    return {};
  }
  rest = url_text.substr(7);
  const std::size_t slash = rest.find('/');
  std::string authority = rest.substr(0, slash);
  if (slash != std::string::npos)
    target = rest.substr(slash);
  const std::size_t colon = authority.rfind(':');
  host = authority.substr(0, colon);
  if (colon != std::string::npos)
    port = authority.substr(colon + 1);
  asio::io_context io;
  asio::ip::tcp::resolver resolver(io);
  asio::ip::tcp::socket socket(io);
  std::string response;
  std::array<char, 16384> chunk{};
  const std::string request =
      "GET " + target + " HTTP/1.0\r\nHost: " + authority + "\r\nConnection: close\r\n\r\n";
  boost::system::error_code failure;
  std::function<void()> read_more = [&] {
    socket.async_read_some(asio::buffer(chunk), [&](boost::system::error_code ec, std::size_t n) {
      response.append(chunk.data(), n);
      if (ec == asio::error::eof)
        return;
      if (ec) {
        failure = ec;
        return;
      }
      read_more();
    });
  };
  resolver.async_resolve(host, port, [&](boost::system::error_code ec, auto results) {
    if (ec) {
      failure = ec;
      return;
    }
    asio::async_connect(socket, results, [&](boost::system::error_code ec2, const auto&) {
      if (ec2) {
        failure = ec2;
        return;
      }
      asio::async_write(socket, asio::buffer(request),
                        [&](boost::system::error_code ec3, std::size_t) {
                          if (ec3) {
                            failure = ec3;
                            return;
                          }
                          read_more();
                        });
    });
  });
  io.run_for(std::chrono::seconds(3));
  if (!io.stopped()) {
    error = "timed out";
    return {};
  }
  if (failure) {
    error = failure.message();
    return {};
  }
  const std::size_t body = response.find("\r\n\r\n");
  if (response.rfind("HTTP/1.", 0) != 0 || body == std::string::npos ||
      response.find(" 200 ") > response.find("\r\n")) {
    error = "bad HTTP response: " + response.substr(0, response.find("\r\n"));
    return {};
  }
  return response.substr(body + 4);
}

// ---- Results ----
struct GroupResult {
  int users = 0;
  int ever_joined = 0;
  int whole_window = 0;
  LatencyHistogram latency{10, 50000};
  std::vector<double> user_p99_ms;
  std::vector<double> user_fps;
  std::uint64_t frames_in_window = 0, frames_missed = 0, users_with_gaps = 0, out_of_order = 0;
  std::uint64_t frame_bytes = 0, frame_avatars = 0;
  std::uint64_t bytes_up = 0, bytes_down = 0;
  std::uint64_t connect_errors = 0, join_errors = 0, disconnects = 0, churn_cycles = 0;
  std::uint64_t server_errors = 0, decode_errors = 0, poses_sent = 0, invalid_sent = 0;
  std::uint64_t whole_window_poses = 0;  // poses sent in the window by whole-window users
};

double quantile(std::vector<double> v, double q) {
  if (v.empty())
    return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
}

int run(const Options& options) {
  Plan plan;
  plan.options = options;
  std::string error;
  auto url = client::parse_url(options.url, &error);
  if (!url)
    throw std::invalid_argument(error);
  if (!options.allow_remote && !client::is_loopback_host(url->host)) {
    throw std::invalid_argument("refusing to load " + url->host +
                                ": not a loopback address (pass --allow-remote if you own it)");
  }
  plan.url = *url;
  std::string mocap =
      options.mocap_dir.empty() ? std::string(EMBODY_DEFAULT_MOCAP_DIR) : options.mocap_dir;
  const auto files = replay::list_bvh_files(mocap);
  if (files.empty())
    throw std::invalid_argument("no *.bvh clips in " + mocap + " (--mocap)");
  plan.clips = replay::load_clips(files, 120.0);

  const int users = options.users;
  const int rooms = (users + options.room_size - 1) / options.room_size;
  const auto ramp_us = static_cast<std::int64_t>(options.ramp_s * 1e6);
  plan.window_start_us = ramp_us + static_cast<std::int64_t>(options.warmup_s * 1e6);
  plan.window_end_us = plan.window_start_us + static_cast<std::int64_t>(options.duration_s * 1e6);

  // Roles: spread each fault over the rooms by a seeded shuffle of the indices.
  std::vector<Role> roles(static_cast<std::size_t>(users), Role::kHealthy);
  {
    std::vector<int> order(static_cast<std::size_t>(users));
    for (int i = 0; i < users; ++i)
      order[static_cast<std::size_t>(i)] = i;
    std::uint64_t r = mix(options.seed);
    for (std::size_t i = order.size(); i > 1; --i) {
      r = mix(r);
      std::swap(order[i - 1], order[static_cast<std::size_t>(r % i)]);
    }
    auto count = [&](double share) {
      return static_cast<std::size_t>(std::llround(share * users));
    };
    std::size_t k = 0;
    for (std::size_t n = count(options.stalled_share); n > 0 && k < order.size(); --n)
      roles[static_cast<std::size_t>(order[k++])] = Role::kStalled;
    for (std::size_t n = count(options.churn_share); n > 0 && k < order.size(); --n)
      roles[static_cast<std::size_t>(order[k++])] = Role::kChurn;
    for (std::size_t n = count(options.invalid_share); n > 0 && k < order.size(); --n)
      roles[static_cast<std::size_t>(order[k++])] = Role::kInvalid;
  }

  std::vector<std::unique_ptr<Shard>> shards;
  for (int t = 0; t < options.io_threads; ++t) {
    shards.push_back(std::make_unique<Shard>(plan));
    shards.back()->room_frames.resize(static_cast<std::size_t>(rooms));
  }
  for (int i = 0; i < users; ++i) {
    const auto at = users > 1 ? static_cast<std::int64_t>(static_cast<double>(ramp_us) * i /
                                                          static_cast<double>(users))
                              : 0;
    Shard& shard = *shards[static_cast<std::size_t>(i % options.io_threads)];
    shard.users.push_back(std::make_unique<User>(shard, plan, i, roles[static_cast<std::size_t>(i)],
                                                 i / options.room_size, i % options.room_size, at));
  }

  char rate_text[32] = "tick-rate";
  if (options.rate_hz > 0.0)
    std::snprintf(rate_text, sizeof rate_text, "%g Hz", options.rate_hz);
  std::fprintf(stderr,
               "embody-loadgen: %d users in %d rooms of %d, %s poses, ramp %g s + warmup %g s, "
               "measuring %g s, %d io thread(s) -> %s\n",
               users, rooms, options.room_size, rate_text, options.ramp_s, options.warmup_s,
               options.duration_s, options.io_threads, plan.url.to_string().c_str());
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);

  const ProcSample self_start_sample = sample_process(0);
  ProcSample server_start = options.server_pid ? sample_process(options.server_pid) : ProcSample{};
  ProcSample server_window_start, self_window_start;
  ProcSample server_window_end, self_window_end;
  double server_rss_peak = server_start.rss_mb;
  double server_rss_window_max = 0.0;

  plan.t0 = Clock::now();
  std::vector<std::thread> threads;
  for (auto& s : shards) {
    Shard* shard = s.get();
    asio::post(shard->io, [shard] { shard->start(); });
    threads.emplace_back([shard] { shard->io.run(); });
  }

  std::string metrics_url = options.metrics_url;
  if (metrics_url.empty()) {
    metrics_url = "http://" + plan.url.host_header() + "/metrics";
  }
  const bool scrape =
      metrics_url != "none" && (!plan.url.tls || metrics_url.rfind("http://", 0) == 0);
  // The server's message counters when the window opens (the scrape at the end gives the rest):
  // server CPU per message is over the same window as its CPU time.
  std::map<std::string, double> metrics_window_start;

  // The main thread samples /proc, prints progress and ends the run.
  double next_progress_s = options.progress_s;
  bool window_started = false;
  while (!g_interrupted && plan.now_us() < plan.window_end_us) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const std::int64_t now = plan.now_us();
    if (!window_started && now >= plan.window_start_us) {
      window_started = true;
      self_window_start = sample_process(0);
      if (options.server_pid)
        server_window_start = sample_process(options.server_pid);
      if (scrape) {
        std::string scrape_error;
        const std::string text = http_get(metrics_url, scrape_error);
        if (scrape_error.empty())
          metrics_window_start = parse_prometheus(text);
      }
    }
    const double t_s = static_cast<double>(now) * 1e-6;
    if (options.progress_s > 0 && t_s >= next_progress_s) {
      next_progress_s += options.progress_s;
      int open = 0, joined = 0;
      std::uint64_t frames = 0;
      for (auto& s : shards) {
        open += s->open.load();
        joined += s->joined.load();
        frames += s->frames.load();
      }
      std::string server;
      if (options.server_pid) {
        const ProcSample p = sample_process(options.server_pid);
        server_rss_peak = std::max(server_rss_peak, p.rss_mb);
        if (window_started)
          server_rss_window_max = std::max(server_rss_window_max, p.rss_mb);
        char buf[96];
        std::snprintf(buf, sizeof buf, ", server RSS %.1f MB", p.rss_mb);
        server = buf;
      }
      std::fprintf(stderr, "[%6.1f s] open %d, joined %d/%d, frames %llu%s%s\n", t_s, open, joined,
                   users, static_cast<unsigned long long>(frames), server.c_str(),
                   window_started ? " (measuring)" : "");
    }
  }
  const bool interrupted = g_interrupted != 0;
  self_window_end = sample_process(0);
  if (options.server_pid) {
    server_window_end = sample_process(options.server_pid);
    server_rss_peak = std::max(server_rss_peak, server_window_end.rss_mb);
    server_rss_window_max = std::max(server_rss_window_max, server_window_end.rss_mb);
  }

  // Scrape while the users are still connected (gauges), then close everyone.
  std::map<std::string, double> metrics;
  std::string metrics_error;
  if (scrape) {
    const std::string text = http_get(metrics_url, metrics_error);
    if (metrics_error.empty())
      metrics = parse_prometheus(text);
  } else if (metrics_url != "none") {
    metrics_error = "skipped";
  }
  for (auto& s : shards) {
    Shard* shard = s.get();
    asio::post(shard->io, [shard] { shard->shutdown(); });
  }
  const auto close_deadline = Clock::now() + std::chrono::seconds(3);
  while (Clock::now() < close_deadline) {
    int live = 0;
    for (auto& s : shards)
      live += s->live.load();
    if (live == 0)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto& s : shards)
    s->io.stop();
  for (auto& t : threads)
    t.join();
  const ProcSample self_end = sample_process(0);
  (void)self_start_sample;
  (void)self_end;

  // ---- Aggregate ----
  const double window_s = static_cast<double>(plan.window_end_us - plan.window_start_us) * 1e-6;
  std::array<GroupResult, kRoles> groups;
  std::uint32_t tick_rate = 0;
  nlohmann::json per_user = nlohmann::json::array();
  std::map<std::uint16_t, std::uint64_t> closes;
  std::map<std::string, std::uint64_t> errors;
  std::uint64_t frame_decodes = 0, frame_reuses = 0, late_steps = 0, pacing_steps = 0;
  double paced_hz = 0.0;  // the pose rate the shards ended with
  for (auto& s : shards) {
    frame_decodes += s->frame_decodes;
    late_steps += s->late_steps;
    pacing_steps += s->steps_before + s->step_index;
    paced_hz = std::max(paced_hz, s->paced_hz);
    frame_reuses += s->frame_reuses;
    for (std::size_t r = 0; r < kRoles; ++r)
      groups[r].latency.merge(s->latency[r]);
    for (const auto& [code, n] : s->closes)
      closes[code] += n;
    for (const auto& [code, n] : s->errors)
      errors[code] += n;
    for (auto& u : s->users) {
      GroupResult& g = groups[static_cast<std::size_t>(u->role)];
      ++g.users;
      if (u->ever_joined)
        ++g.ever_joined;
      // Still connected at the end: on_closed ran during shutdown, after the window.
      if (u->joined_whole_window) {
        ++g.whole_window;
        g.user_fps.push_back(static_cast<double>(u->frames_in_window) / window_s);
        g.whole_window_poses += u->poses_in_window;
      }
      if (u->latency.count() > 0)
        g.user_p99_ms.push_back(u->latency.percentile_ms(0.99));
      g.frames_in_window += u->frames_in_window;
      g.frames_missed += u->frames_missed;
      g.users_with_gaps += u->frames_missed > 0 ? 1 : 0;
      g.out_of_order += u->frames_out_of_order;
      g.frame_bytes += u->frame_bytes_window;
      g.frame_avatars += u->avatars_in_frames_window;
      g.bytes_up += u->bytes_up_window;
      g.bytes_down += u->bytes_down_window;
      g.connect_errors += u->connect_errors;
      g.join_errors += u->join_errors + (u->ever_joined ? 0 : (u->connect_errors ? 0 : 1));
      g.disconnects += u->disconnects;
      g.churn_cycles += u->churn_cycles;
      g.server_errors += u->server_errors;
      g.decode_errors += u->decode_errors;
      g.poses_sent += u->poses_sent;
      g.invalid_sent += u->invalid_sent;
      tick_rate = std::max(tick_rate, u->tick_rate_hz);
      per_user.push_back({{"index", u->index},
                          {"role", kRoleNames[static_cast<std::size_t>(u->role)]},
                          {"room", u->room},
                          {"joined", u->ever_joined},
                          {"frames", u->frames_in_window},
                          {"missed", u->frames_missed},
                          {"p50_ms", u->latency.percentile_ms(0.5)},
                          {"p99_ms", u->latency.percentile_ms(0.99)},
                          {"max_ms", u->latency.max_ms()},
                          {"disconnects", u->disconnects}});
    }
  }

  // ---- Report ----
  const auto mean = [](const std::vector<double>& v) {
    double sum = 0.0;
    for (double x : v)
      sum += x;
    return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
  };
  const auto min_of = [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end());
  };
  std::printf(
      "\nembody-loadgen: %d users in %d rooms of %d, %g Hz poses, %.1f s measured, "
      "server tick %u Hz%s\n",
      users, rooms, options.room_size, paced_hz, window_s, tick_rate,
      interrupted ? " (INTERRUPTED)" : "");
  std::printf(
      "latency = pose sent -> first frame carrying its seq, ms; fps per user over the "
      "window; bytes are WebSocket payload per user per second\n");
  std::printf("%-8s %5s %6s | %6s %6s %6s %6s %7s | %6s %6s %6s %6s | %8s %8s | %4s %4s %4s\n",
              "group", "users", "joined", "p50", "p95", "p99", "max", "worstU", "fps", "minfps",
              "kept%", "missed", "up", "down", "cErr", "jErr", "disc");
  nlohmann::json json_groups = nlohmann::json::object();
  for (std::size_t r = 0; r < kRoles; ++r) {
    const GroupResult& g = groups[r];
    if (g.users == 0)
      continue;
    const double fps = mean(g.user_fps);
    const double kept = tick_rate > 0 ? 100.0 * fps / tick_rate : 0.0;
    const double up = static_cast<double>(g.bytes_up) / window_s / g.users;
    const double down = static_cast<double>(g.bytes_down) / window_s / g.users;
    const double worst_user_p99 =
        g.user_p99_ms.empty() ? 0.0 : *std::max_element(g.user_p99_ms.begin(), g.user_p99_ms.end());
    std::printf(
        "%-8s %5d %6d | %6.2f %6.2f %6.2f %6.2f %7.2f | %6.2f %6.2f %6.1f %6llu | %8.0f "
        "%8.0f | %4llu %4llu %4llu\n",
        kRoleNames[r], g.users, g.ever_joined, g.latency.percentile_ms(0.5),
        g.latency.percentile_ms(0.95), g.latency.percentile_ms(0.99), g.latency.max_ms(),
        worst_user_p99, fps, min_of(g.user_fps), kept,
        static_cast<unsigned long long>(g.frames_missed), up, down,
        static_cast<unsigned long long>(g.connect_errors),
        static_cast<unsigned long long>(g.join_errors),
        static_cast<unsigned long long>(g.disconnects));
    json_groups[kRoleNames[r]] = {
        {"users", g.users},
        {"joined", g.ever_joined},
        {"joined_whole_window", g.whole_window},
        {"latency_ms",
         {{"samples", g.latency.count()},
          {"mean", g.latency.mean_ms()},
          {"p50", g.latency.percentile_ms(0.5)},
          {"p95", g.latency.percentile_ms(0.95)},
          {"p99", g.latency.percentile_ms(0.99)},
          {"max", g.latency.max_ms()},
          {"user_p99_median", quantile(g.user_p99_ms, 0.5)},
          {"user_p99_worst", worst_user_p99}}},
        {"frames_per_s_mean", fps},
        {"frames_per_s_min", min_of(g.user_fps)},
        {"frame_rate_kept_pct", kept},
        {"frames_in_window", g.frames_in_window},
        {"frames_missed", g.frames_missed},
        {"users_with_missed_frames", g.users_with_gaps},
        {"frames_out_of_order", g.out_of_order},
        {"bytes_up_per_user_s", up},
        {"bytes_down_per_user_s", down},
        {"frame_bytes_mean", g.frames_in_window ? static_cast<double>(g.frame_bytes) /
                                                      static_cast<double>(g.frames_in_window)
                                                : 0.0},
        {"avatars_per_frame_mean", g.frames_in_window ? static_cast<double>(g.frame_avatars) /
                                                            static_cast<double>(g.frames_in_window)
                                                      : 0.0},
        {"connect_errors", g.connect_errors},
        {"join_errors", g.join_errors},
        {"disconnects", g.disconnects},
        {"churn_cycles", g.churn_cycles},
        {"server_error_messages", g.server_errors},
        {"decode_errors", g.decode_errors},
        {"poses_sent", g.poses_sent},
        {"invalid_poses_sent", g.invalid_sent}};
  }
  const GroupResult& healthy = groups[0];
  if (healthy.frames_in_window > 0) {
    const double frame_bytes =
        static_cast<double>(healthy.frame_bytes) / static_cast<double>(healthy.frames_in_window);
    const double avatars =
        static_cast<double>(healthy.frame_avatars) / static_cast<double>(healthy.frames_in_window);
    std::printf(
        "frames: %.1f bytes on average for %.1f avatars = %.2f bytes per avatar "
        "(header %zu)\n",
        frame_bytes, avatars,
        avatars > 0 ? (frame_bytes - proto::kFrameHeaderBytes) / avatars : 0.0,
        proto::kFrameHeaderBytes);
  }
  std::string closes_text, errors_text;
  nlohmann::json json_closes = nlohmann::json::object(), json_errors = nlohmann::json::object();
  for (const auto& [code, n] : closes) {
    closes_text += " " + std::to_string(code) + "x" + std::to_string(n);
    json_closes[std::to_string(code)] = n;
  }
  for (const auto& [code, n] : errors) {
    errors_text += " " + code + "x" + std::to_string(n);
    json_errors[code] = n;
  }
  std::printf("closes by the server:%s\nerror messages:%s\n",
              closes_text.empty() ? " none" : closes_text.c_str(),
              errors_text.empty() ? " none" : errors_text.c_str());

  // ---- CPU per message and per user, and whether the load generator kept its pacing ----
  // Messages through the server in the window: WebSocket messages in (embody_messages_in_total:
  // poses, joins, pings) plus frames out (embody_frames_sent_total), from the scrapes at the
  // window's start and end; 0 when either scrape failed.
  const auto window_delta = [&](std::string_view name) {
    if (metrics_window_start.empty() || metrics.empty())
      return 0.0;
    return metric_sum(metrics, name) - metric_sum(metrics_window_start, name);
  };
  const double messages_in = window_delta("embody_messages_in_total");
  const double messages_out = window_delta("embody_frames_sent_total");
  const double messages = messages_in + messages_out;
  const double self_cpu = self_window_end.cpu_s - self_window_start.cpu_s;
  const double self_user = self_window_end.user_s - self_window_start.user_s;
  const double self_sys = self_window_end.sys_s - self_window_start.sys_s;
  const double pct = 100.0 / window_s;
  nlohmann::json json_server = nlohmann::json::object();
  if (options.server_pid && server_window_start.ok && server_window_end.ok) {
    const double cpu = server_window_end.cpu_s - server_window_start.cpu_s;
    const double user = server_window_end.user_s - server_window_start.user_s;
    const double sys = server_window_end.sys_s - server_window_start.sys_s;
    const double us_per_message = messages > 0 ? cpu * 1e6 / messages : 0.0;
    const double pct_per_user = users > 0 ? cpu * pct / users : 0.0;
    std::printf(
        "server pid %d: CPU %.0f %% of one core while measuring (user %.0f %%, kernel %.0f %%), "
        "RSS start %.1f MB, end of window %.1f MB, peak %.1f MB\n",
        options.server_pid, cpu * pct, user * pct, sys * pct, server_start.rss_mb,
        server_window_end.rss_mb, server_rss_peak);
    std::printf(
        "server cost: %.2f us of CPU per message (user %.2f + kernel %.2f; %.0f messages/s = "
        "%.0f in + %.0f frames out), %.3f %% of a core per user\n",
        us_per_message, messages > 0 ? user * 1e6 / messages : 0.0,
        messages > 0 ? sys * 1e6 / messages : 0.0, messages / window_s, messages_in / window_s,
        messages_out / window_s, pct_per_user);
    json_server = {{"pid", options.server_pid},
                   {"cpu_pct_of_one_core", cpu * pct},
                   {"cpu_user_pct_of_one_core", user * pct},
                   {"cpu_kernel_pct_of_one_core", sys * pct},
                   {"messages_in_per_s", messages_in / window_s},
                   {"messages_out_per_s", messages_out / window_s},
                   {"cpu_us_per_message", us_per_message},
                   {"cpu_user_us_per_message", messages > 0 ? user * 1e6 / messages : 0.0},
                   {"cpu_kernel_us_per_message", messages > 0 ? sys * 1e6 / messages : 0.0},
                   {"cpu_pct_per_user", pct_per_user},
                   {"rss_mb_start", server_start.rss_mb},
                   {"rss_mb_window_end", server_window_end.rss_mb},
                   {"rss_mb_window_max", server_rss_window_max},
                   {"rss_mb_peak", server_rss_peak}};
  }
  // Pacing: the healthy users present for the whole window should have sent rate x window poses
  // each, and the shards should not have skipped pacing steps. A run that misses either measured
  // the load generator's own queueing as much as the server.
  const GroupResult& paced = groups[0];
  const double poses_expected = paced.whole_window * paced_hz * window_s;
  const double poses_kept =
      poses_expected > 0 ? static_cast<double>(paced.whole_window_poses) / poses_expected : 1.0;
  const double late_share =
      pacing_steps > 0 ? static_cast<double>(late_steps) / static_cast<double>(pacing_steps) : 0.0;
  const bool loadgen_behind = poses_kept < 0.97 || late_share > 0.01;
  std::printf(
      "loadgen: CPU %.0f %% of one core while measuring (user %.0f %%, kernel %.0f %%), %.3f %% "
      "per user; %llu frames decoded, %llu reused from the room cache; pacing: %.1f %% of the "
      "poses due sent, %llu of %llu pacing steps skipped -> %s\n",
      self_cpu * pct, self_user * pct, self_sys * pct, users > 0 ? self_cpu * pct / users : 0.0,
      static_cast<unsigned long long>(frame_decodes), static_cast<unsigned long long>(frame_reuses),
      100.0 * poses_kept, static_cast<unsigned long long>(late_steps),
      static_cast<unsigned long long>(pacing_steps),
      loadgen_behind ? "BEHIND: this run measured the load generator" : "kept its pacing");

  nlohmann::json json_metrics = nlohmann::json::object();
  if (!metrics.empty()) {
    const double overruns = metric_sum(metrics, "embody_tick_overruns_total");
    const double skipped = metric_sum(metrics, "embody_ticks_skipped_total");
    const double ticks = metric_sum(metrics, "embody_ticks_total");
    const double dropped = metric_sum(metrics, "embody_frames_dropped_total");
    const double sent = metric_sum(metrics, "embody_frames_sent_total");
    const double rejected = metric_sum(metrics, "embody_poses_rejected_total");
    const double tick_p50 = histogram_quantile(metrics, "embody_tick_duration_seconds", 0.5);
    const double tick_p99 = histogram_quantile(metrics, "embody_tick_duration_seconds", 0.99);
    const double solve_p99 = histogram_quantile(metrics, "embody_solve_duration_seconds", 0.99);
    std::printf(
        "server /metrics (whole server lifetime): ticks %.0f, overruns %.0f, skipped "
        "%.0f, tick work p50 %.2f ms p99 %.2f ms, solve p99 %.3f ms, frames sent %.0f, "
        "dropped %.0f, poses rejected %.0f\n",
        ticks, overruns, skipped, tick_p50 * 1e3, tick_p99 * 1e3, solve_p99 * 1e3, sent, dropped,
        rejected);
    json_metrics = {{"ticks", ticks},
                    {"tick_overruns", overruns},
                    {"ticks_skipped", skipped},
                    {"tick_duration_p50_ms", tick_p50 * 1e3},
                    {"tick_duration_p99_ms", tick_p99 * 1e3},
                    {"solve_duration_p99_ms", solve_p99 * 1e3},
                    {"frames_sent", sent},
                    {"frames_dropped", dropped},
                    {"poses_rejected", rejected},
                    {"raw", metrics}};
  } else {
    std::printf("server /metrics: not scraped (%s)\n",
                metrics_error.empty() ? "disabled" : metrics_error.c_str());
  }

  // ---- Verdicts ----
  std::vector<std::string> failures;
  if (options.fail_p99_ms > 0.0 || options.fail_on_missed) {
    const double joined_share =
        healthy.users ? static_cast<double>(healthy.ever_joined) / healthy.users : 1.0;
    if (joined_share + 1e-9 < options.min_joined_share) {
      failures.push_back("only " + std::to_string(healthy.ever_joined) + " of " +
                         std::to_string(healthy.users) + " healthy users joined");
    }
    if (healthy.latency.count() == 0)
      failures.push_back("no latency samples");
  }
  if (options.fail_p99_ms > 0.0 && healthy.latency.percentile_ms(0.99) > options.fail_p99_ms) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "healthy p99 %.2f ms > %.2f ms",
                  healthy.latency.percentile_ms(0.99), options.fail_p99_ms);
    failures.push_back(buf);
  }
  if (options.fail_on_missed && (healthy.frames_missed > 0 || healthy.disconnects > 0)) {
    failures.push_back(std::to_string(healthy.frames_missed) + " frames missed and " +
                       std::to_string(healthy.disconnects) + " disconnects for healthy users");
  }
  if (interrupted)
    failures.push_back("interrupted");
  for (const auto& f : failures)
    std::printf("FAIL: %s\n", f.c_str());
  if (failures.empty() && (options.fail_p99_ms > 0.0 || options.fail_on_missed)) {
    std::printf("PASS\n");
  }

  if (!options.json_path.empty()) {
    nlohmann::json doc = {{"config",
                           {{"url", plan.url.to_string()},
                            {"users", users},
                            {"rooms", rooms},
                            {"room_size", options.room_size},
                            {"rate_hz", paced_hz},
                            {"rate_follows_tick", options.rate_hz == 0.0},
                            {"ramp_s", options.ramp_s},
                            {"warmup_s", options.warmup_s},
                            {"duration_s", options.duration_s},
                            {"io_threads", options.io_threads},
                            {"stalled_share", options.stalled_share},
                            {"churn_share", options.churn_share},
                            {"invalid_share", options.invalid_share}}},
                          {"tick_rate_hz", tick_rate},
                          {"window_s", window_s},
                          {"groups", json_groups},
                          {"closes_by_server", json_closes},
                          {"error_messages", json_errors},
                          {"server_process", json_server},
                          {"loadgen_cpu_pct_of_one_core", self_cpu * pct},
                          {"loadgen_cpu_user_pct_of_one_core", self_user * pct},
                          {"loadgen_cpu_kernel_pct_of_one_core", self_sys * pct},
                          {"loadgen_cpu_pct_per_user", users > 0 ? self_cpu * pct / users : 0.0},
                          {"loadgen_poses_sent_share", poses_kept},
                          {"loadgen_pacing_steps", pacing_steps},
                          {"loadgen_behind", loadgen_behind},
                          {"loadgen_frame_decodes", frame_decodes},
                          {"loadgen_frame_reuses", frame_reuses},
                          {"loadgen_late_pacing_steps", late_steps},
                          {"metrics", json_metrics},
                          {"failures", failures},
                          {"users", per_user}};
    const std::string text = doc.dump(2) + "\n";
    if (options.json_path == "-") {
      std::fputs(text.c_str(), stdout);
    } else if (FILE* f = std::fopen(options.json_path.c_str(), "w")) {
      std::fputs(text.c_str(), f);
      std::fclose(f);
    } else {
      std::fprintf(stderr, "embody-loadgen: cannot write %s\n", options.json_path.c_str());
    }
  }
  return failures.empty() ? 0 : 1;
}

}  // namespace
}  // namespace embody::loadgen

int main(int argc, char** argv) {
  try {
    const embody::loadgen::Options options = embody::loadgen::parse_options(argc, argv);
    return embody::loadgen::run(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embody-loadgen: %s\n", e.what());
    return 2;
  }
}
