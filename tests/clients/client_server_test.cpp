// embody_client against the real embody-server on 127.0.0.1 (ephemeral port): join, stream
// poses, frames that carry our own last seq, reconnect after a server restart, clean close.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <thread>

#include <gtest/gtest.h>

#include "embody/client/client.h"
#include "server_process.h"

namespace embody::client {
namespace {

using namespace std::chrono_literals;

proto::PoseMessage standing_pose(double t_s) {
  proto::PoseMessage pose;
  pose.valid_mask = 0b111;
  const float sway = 0.02f * static_cast<float>(std::sin(t_s));
  pose.devices[0] = {{sway, 1.6f, 0.f}, {}};
  pose.devices[1] = {{-0.25f + sway, 0.9f, -0.1f}, {}};
  pose.devices[2] = {{0.25f + sway, 0.9f, -0.1f}, {}};
  return pose;
}

ClientOptions options_for(const test::ServerProcess& server, const std::string& name) {
  ClientOptions o;
  o.url = server.url();
  o.room = "client-test";
  o.name = name;
  o.backoff = {50ms, 500ms, 2.0, 0.1};
  o.connect_timeout = 2s;
  return o;
}

// Runs a 72 Hz "game loop" until `done` says so or the deadline passes; returns whether done.
bool run_loop(Client& client, std::chrono::milliseconds limit,
              const std::function<bool(const Event&)>& on_event, bool send = true) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  std::vector<Event> events;
  while (std::chrono::steady_clock::now() < deadline) {
    if (send)
      client.send_pose(standing_pose(client.now_s()));
    events.clear();
    client.poll(events);
    for (const Event& e : events) {
      if (on_event(e))
        return true;
    }
    std::this_thread::sleep_for(14ms);
  }
  return false;
}

bool wait_joined(Client& client, std::chrono::milliseconds limit) {
  return run_loop(client, limit,
                  [](const Event& e) { return std::holds_alternative<proto::WelcomeMessage>(e); });
}

// Until a frame carries this client's avatar with one of its poses applied (last_seq != 0).
bool wait_own_pose_in_a_frame(Client& client, std::chrono::milliseconds limit) {
  return run_loop(client, limit, [&](const Event& e) {
    const auto* f = std::get_if<FrameReceived>(&e);
    if (f == nullptr)
      return false;
    for (const auto& a : f->frame.avatars) {
      if (a.avatar_id == client.avatar_id() && a.last_seq != 0)
        return true;
    }
    return false;
  });
}

// The first Disconnected event within `limit`, or nothing.
std::optional<Disconnected> wait_disconnected(Client& client, std::chrono::milliseconds limit) {
  std::optional<Disconnected> seen;
  run_loop(client, limit, [&](const Event& e) {
    if (const auto* d = std::get_if<Disconnected>(&e))
      seen = *d;
    return seen.has_value();
  });
  return seen;
}

TEST(ClientServer, JoinsAndGetsAWelcomeWithItsAvatar) {
  test::ServerProcess server;
  ASSERT_TRUE(server.started());
  Client client(options_for(server, "joiner"));
  client.start();
  proto::WelcomeMessage welcome;
  ASSERT_TRUE(run_loop(client, 5s, [&](const Event& e) {
    if (const auto* w = std::get_if<proto::WelcomeMessage>(&e)) {
      welcome = *w;
      return true;
    }
    return false;
  }));
  EXPECT_EQ(client.state(), ClientState::kJoined);
  EXPECT_NE(welcome.avatar_id, 0);
  EXPECT_EQ(client.avatar_id(), welcome.avatar_id);
  EXPECT_EQ(welcome.room, "client-test");
  EXPECT_EQ(welcome.tick_rate_hz, 60u);
  ASSERT_FALSE(welcome.avatars.empty());
  client.stop();
  EXPECT_EQ(client.state(), ClientState::kStopped);
}

TEST(ClientServer, PosePeriodIsOneTickOfTheWelcome) {
  test::ServerProcess server(0, {"--tick-hz", "30"});
  ASSERT_TRUE(server.started());
  Client client(options_for(server, "ticker"));
  EXPECT_EQ(client.pose_period(), std::chrono::nanoseconds(1'000'000'000 / 60));  // no welcome yet
  client.start();
  ASSERT_TRUE(run_loop(client, 5s, [&](const Event& e) {
    return std::holds_alternative<proto::WelcomeMessage>(e);
  }));
  EXPECT_EQ(client.tick_rate_hz(), 30u);
  EXPECT_EQ(client.pose_period(), std::chrono::nanoseconds(1'000'000'000 / 30));
  client.stop();
}

TEST(ClientServer, FramesCarryTheLastSeqOfOurOwnPoses) {
  test::ServerProcess server;
  ASSERT_TRUE(server.started());
  Client client(options_for(server, "streamer"));
  client.start();
  ASSERT_TRUE(wait_joined(client, 5s));
  std::uint32_t last_sent = 0;
  std::uint32_t best_seen = 0;
  std::uint32_t previous_tick = 0;
  int frames = 0, ticks_out_of_order = 0;
  const auto deadline = std::chrono::steady_clock::now() + 2s;
  std::vector<Event> events;
  while (std::chrono::steady_clock::now() < deadline) {
    if (const std::uint32_t seq = client.send_pose(standing_pose(client.now_s())); seq != 0) {
      if (last_sent != 0) {  // wait_joined() sent the first ones
        EXPECT_EQ(seq, last_sent + 1);
      }
      last_sent = seq;
    }
    events.clear();
    client.poll(events);
    for (const Event& e : events) {
      const auto* f = std::get_if<FrameReceived>(&e);
      if (f == nullptr)
        continue;
      ++frames;
      if (f->frame.header.tick <= previous_tick)
        ++ticks_out_of_order;
      previous_tick = f->frame.header.tick;
      for (const auto& a : f->frame.avatars) {
        if (a.avatar_id != client.avatar_id())
          continue;
        EXPECT_LE(a.last_seq, last_sent);
        best_seen = std::max(best_seen, a.last_seq);
      }
    }
    std::this_thread::sleep_for(14ms);
  }
  EXPECT_GT(frames, 60);  // ~120 at 60 Hz; a loaded CI machine may lose some to poll pacing
  EXPECT_EQ(ticks_out_of_order, 0);
  EXPECT_GT(best_seen, 0u);
  EXPECT_GE(best_seen + 10, last_sent);  // within ~140 ms of the newest pose
  EXPECT_GT(client.stats().poses_sent, 100u);
}

TEST(ClientServer, RefusesInvalidPosesWithoutSendingThem) {
  test::ServerProcess server;
  ASSERT_TRUE(server.started());
  Client client(options_for(server, "nan"));
  client.start();
  ASSERT_TRUE(wait_joined(client, 5s));
  proto::PoseMessage pose = standing_pose(0.0);
  pose.devices[0].position_ws.x = std::nanf("");
  EXPECT_EQ(client.send_pose(pose), 0u);
  pose = standing_pose(0.0);
  pose.devices[1].orientation_ws = {0.f, 0.f, 0.f, 2.f};
  EXPECT_EQ(client.send_pose(pose), 0u);
  EXPECT_NE(client.send_pose(standing_pose(0.0)), 0u);
}

TEST(ClientServer, OthersSeeUsJoinAndLeaveOnStop) {
  test::ServerProcess server;
  ASSERT_TRUE(server.started());
  Client watcher(options_for(server, "watcher"));
  watcher.start();
  ASSERT_TRUE(wait_joined(watcher, 5s));
  auto visitor = std::make_unique<Client>(options_for(server, "visitor"));
  visitor->start();
  ASSERT_TRUE(wait_joined(*visitor, 5s));
  const std::uint16_t visitor_id = visitor->avatar_id();
  ASSERT_TRUE(run_loop(watcher, 3s, [&](const Event& e) {
    const auto* j = std::get_if<proto::AvatarJoinedMessage>(&e);
    return j != nullptr && j->avatar.id == visitor_id && j->avatar.name == "visitor";
  }));
  const auto t0 = std::chrono::steady_clock::now();
  visitor->stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2500ms);
  visitor.reset();
  EXPECT_TRUE(run_loop(watcher, 3s, [&](const Event& e) {
    const auto* l = std::get_if<proto::AvatarLeftMessage>(&e);
    return l != nullptr && l->id == visitor_id;
  }));
}

TEST(ClientServer, ReconnectsWithBackoffAfterTheServerRestarts) {
  auto server = std::make_unique<test::ServerProcess>();
  ASSERT_TRUE(server->started());
  const std::uint16_t port = server->port();
  Client client(options_for(*server, "phoenix"));
  client.start();
  ASSERT_TRUE(wait_joined(client, 5s));

  server->stop();
  const std::optional<Disconnected> lost = wait_disconnected(client, 5s);
  ASSERT_TRUE(lost.has_value());
  EXPECT_TRUE(lost->will_retry);
  // SIGTERM drains: 1001 with a reason that says to come back (protocol.md §8).
  EXPECT_EQ(lost->close.code, 1001);
  EXPECT_NE(lost->close.reason.find("reconnect"), std::string::npos) << lost->close.reason;
  std::this_thread::sleep_for(300ms);  // a few refused attempts while the server is down
  EXPECT_NE(client.state(), ClientState::kJoined);

  server = std::make_unique<test::ServerProcess>(port);
  ASSERT_TRUE(server->started()) << "could not restart on port " << port;
  ASSERT_TRUE(wait_joined(client, 8s));
  EXPECT_EQ(client.state(), ClientState::kJoined);
  EXPECT_GE(client.stats().joins, 2u);
  // Poses flow again and frames carry them.
  EXPECT_TRUE(wait_own_pose_in_a_frame(client, 3s));
}

TEST(ClientServer, GivesUpWhenReconnectIsOff) {
  test::ServerProcess server;
  ASSERT_TRUE(server.started());
  ClientOptions o = options_for(server, "once");
  o.reconnect = false;
  Client client(o);
  client.start();
  ASSERT_TRUE(wait_joined(client, 5s));
  server.stop();
  const std::optional<Disconnected> lost = wait_disconnected(client, 5s);
  ASSERT_TRUE(lost.has_value());
  EXPECT_FALSE(lost->will_retry);
  EXPECT_EQ(client.state(), ClientState::kFailed);
}

TEST(ClientServer, PollNeverBlocksTheGameLoop) {
  test::ServerProcess server;
  ASSERT_TRUE(server.started());
  Client client(options_for(server, "fast-loop"));
  client.start();
  ASSERT_TRUE(wait_joined(client, 5s));
  std::vector<Event> events;
  auto worst = std::chrono::nanoseconds(0);
  const auto deadline = std::chrono::steady_clock::now() + 1s;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto t0 = std::chrono::steady_clock::now();
    client.send_pose(standing_pose(client.now_s()));
    events.clear();
    client.poll(events);
    worst = std::max(worst, std::chrono::steady_clock::now() - t0);
    std::this_thread::sleep_for(2ms);
  }
  // poll() takes a mutex the network thread holds only to push an event; generous for a shared,
  // overloaded CI machine (a preempted holder), the point is that nothing waits on the network.
  EXPECT_LT(worst, 50ms);
  // Not polling for a while keeps at most max_queued_frames frames.
  std::this_thread::sleep_for(500ms);
  events.clear();
  client.poll(events);
  std::size_t frames = 0;
  for (const Event& e : events)
    frames += std::holds_alternative<FrameReceived>(e) ? 1 : 0;
  EXPECT_LE(frames, 8u);
  EXPECT_GT(client.stats().frames_dropped, 0u);
}

// wss://: a self-signed certificate made with the openssl CLI, trusted through TlsOptions::ca_file.
class TlsCertificate {
 public:
  TlsCertificate() {
    dir_ = std::filesystem::temp_directory_path() /
           ("embody-client-tls-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    const std::string command =
        "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost -addext "
        "subjectAltName=DNS:localhost -keyout " +
        key() + " -out " + cert() + " >/dev/null 2>&1";
    ok_ = std::system(command.c_str()) == 0;
  }
  ~TlsCertificate() { std::filesystem::remove_all(dir_); }
  bool ok() const { return ok_; }
  std::string cert() const { return (dir_ / "cert.pem").string(); }
  std::string key() const { return (dir_ / "key.pem").string(); }

 private:
  std::filesystem::path dir_;
  bool ok_ = false;
};

TEST(ClientServer, JoinsOverWssWithATrustedCertificate) {
  TlsCertificate certificate;
  if (!certificate.ok())
    GTEST_SKIP() << "openssl CLI not available";
  test::ServerProcess server(0, {"--tls-cert", certificate.cert(), "--tls-key", certificate.key()});
  ASSERT_TRUE(server.started());
  ClientOptions o = options_for(server, "secure");
  o.url = "wss://localhost:" + std::to_string(server.port()) + "/v1/avatar";
  o.tls.ca_file = certificate.cert();
  Client client(o);
  client.start();
  ASSERT_TRUE(wait_joined(client, 5s));
  EXPECT_TRUE(wait_own_pose_in_a_frame(client, 3s));
}

TEST(ClientServer, RefusesAnUntrustedCertificate) {
  TlsCertificate certificate;
  if (!certificate.ok())
    GTEST_SKIP() << "openssl CLI not available";
  test::ServerProcess server(0, {"--tls-cert", certificate.cert(), "--tls-key", certificate.key()});
  ASSERT_TRUE(server.started());
  ClientOptions o = options_for(server, "trusting-nobody");
  o.url = "wss://localhost:" + std::to_string(server.port()) + "/v1/avatar";
  o.reconnect = false;  // the system trust store does not know our self-signed certificate
  Client client(o);
  client.start();
  const std::optional<Disconnected> seen = wait_disconnected(client, 5s);
  ASSERT_TRUE(seen.has_value());
  EXPECT_FALSE(seen->close.opened);
  EXPECT_NE(seen->close.reason.find("tls handshake"), std::string::npos) << seen->close.reason;
  EXPECT_EQ(client.stats().joins, 0u);
}

}  // namespace
}  // namespace embody::client
