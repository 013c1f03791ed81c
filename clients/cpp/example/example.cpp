// embody-client-example: the smallest game loop on embody_client. Joins a room, streams a
// standing user who slowly turns (HMD at 1.6 m, hands at the hips) at the server's tick rate, and
// prints what the server says.
//
//   embody-client-example [URL] [ROOM] [SECONDS]
//   embody-client-example ws://127.0.0.1:8080/v1/avatar lobby 5
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "embody/client/client.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

embody::proto::PoseMessage standing_pose(double t_s) {
  namespace p = embody::proto;
  p::PoseMessage pose;
  pose.valid_mask = 0b111;
  const double yaw = 0.3 * std::sin(0.5 * t_s);  // radians about +Y
  const p::Quat q{0.f, static_cast<float>(std::sin(yaw / 2)), 0.f,
                  static_cast<float>(std::cos(yaw / 2))};
  pose.devices[0] = {{0.f, 1.6f, 0.f}, q};
  pose.devices[1] = {{-0.25f, 0.9f, -0.1f}, q};
  pose.devices[2] = {{0.25f, 0.9f, -0.1f}, q};
  return pose;
}

}  // namespace

int main(int argc, char** argv) {
  embody::client::ClientOptions options;
  options.url = argc > 1 ? argv[1] : "ws://127.0.0.1:8080/v1/avatar";
  options.room = argc > 2 ? argv[2] : "lobby";
  const double seconds = argc > 3 ? std::atof(argv[3]) : 5.0;
  options.name = "example";
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  try {
    embody::client::Client client(options);
    client.start();
    const auto start = std::chrono::steady_clock::now();
    auto next = start;
    std::uint64_t frames = 0;
    while (!g_stop &&
           std::chrono::steady_clock::now() - start < std::chrono::duration<double>(seconds)) {
      client.send_pose(standing_pose(client.now_s()));
      client.poll([&](const embody::client::Event& event) {
        namespace p = embody::proto;
        if (const auto* w = std::get_if<p::WelcomeMessage>(&event)) {
          std::printf("welcome: avatar %u in room '%s', %u Hz, %zu avatars\n", w->avatar_id,
                      w->room.c_str(), w->tick_rate_hz, w->avatars.size());
        } else if (const auto* j = std::get_if<p::AvatarJoinedMessage>(&event)) {
          std::printf("joined: %u '%s'\n", j->avatar.id, j->avatar.name.c_str());
        } else if (const auto* l = std::get_if<p::AvatarLeftMessage>(&event)) {
          std::printf("left: %u\n", l->id);
        } else if (const auto* e = std::get_if<p::ErrorMessage>(&event)) {
          std::printf("error: %s: %s\n", std::string(p::to_string(e->code)).c_str(),
                      e->message.c_str());
        } else if (const auto* f = std::get_if<embody::client::FrameReceived>(&event)) {
          if (frames++ % 60 == 0) {
            for (const auto& a : f->frame.avatars) {
              if (a.avatar_id != client.avatar_id())
                continue;
              std::printf(
                  "frame: tick %u, %zu avatars, %zu bytes; mine: last_seq %u, hips "
                  "(%.3f, %.3f, %.3f)\n",
                  f->frame.header.tick, f->frame.avatars.size(), f->wire_bytes, a.last_seq,
                  a.root_position_ws.x, a.root_position_ws.y, a.root_position_ws.z);
            }
          }
        } else if (const auto* d = std::get_if<embody::client::Disconnected>(&event)) {
          std::printf("disconnected: code %u '%s'%s\n", d->close.code, d->close.reason.c_str(),
                      d->will_retry ? ", retrying" : "");
        }
      });
      next += client.pose_period();  // one pose a tick
      std::this_thread::sleep_until(next);
    }
    client.stop();
    const auto s = client.stats();
    std::printf("done: %llu frames, %llu poses sent, %llu connects\n",
                static_cast<unsigned long long>(s.frames_received),
                static_cast<unsigned long long>(s.poses_sent),
                static_cast<unsigned long long>(s.connects));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embody-client-example: %s\n", e.what());
    return 2;
  }
  return 0;
}
