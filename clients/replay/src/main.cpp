// embody-replay: streams motion-capture clips' head and wrist tracks to a room as one or more
// users (demo bots, the compose session, tests). See --help.
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "embody/client/cli.h"
#include "embody/client/client.h"
#include "embody/replay/mocap_track.h"

namespace {

constexpr const char* kHelp =
    R"(embody-replay: stream BVH clips' head and wrist tracks to an Embody room as bots

usage: embody-replay [options] FILE.bvh [FILE.bvh ...]

  --url URL           server endpoint (default ws://127.0.0.1:8080/v1/avatar; wss:// for TLS)
  --room ROOM         room to join (default lobby)
  --users N           bots to run, 1..256 (default 1); bot i replays clip i mod #FILES
  --name PREFIX       display names PREFIX-1 .. PREFIX-N (default replay)
  --rate HZ           poses per second per bot, 1..120 (default 72)
  --loop              play each clip forward then backward forever (no jump at the loop point)
  --start-offset S    clip time, seconds, at which every bot starts (default 0)
  --stagger S         bot i starts a further i*S seconds into its clip (default 1.7)
  --speed X           playback speed, clip seconds per second, > 0 (default 1)
  --spread M          bots stand on a square grid M metres apart, centred on the origin
                      (default 1.5; 0 puts every bot at the clip's own start position)
  --duration S        stop after S seconds (default 0: when every clip has played once, or
                      never with --loop)
  --progress S        print a progress line every S seconds (default 5; 0: never)
  --token TOKEN       join token (when the server requires them)
  --ca-file FILE      PEM trust store for wss:// (default: the system's)
  --insecure          wss:// without certificate verification (self-signed test servers)
  -h, --help          this text

Bots reconnect with exponential backoff when the server goes away (it may start after them).
Exit status: 0 when done or stopped by SIGINT/SIGTERM; 1 when no bot ever joined; 2 on usage or
file errors.
)";

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

struct Args {
  std::string url = "ws://127.0.0.1:8080/v1/avatar";
  std::string room = "lobby";
  std::string name = "replay";
  int users = 1;
  double rate_hz = 72.0;
  bool loop = false;
  double start_offset_s = 0.0;
  double stagger_s = 1.7;
  double speed = 1.0;
  double spread_m = 1.5;
  double duration_s = 0.0;
  double progress_s = 5.0;
  std::string token;
  std::string ca_file;
  bool insecure = false;
  std::vector<std::string> files;
};

using embody::client::cli::number;

Args parse_args(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() { return embody::client::cli::value_after(argc, argv, i, arg); };
    if (arg == "-h" || arg == "--help") {
      std::fputs(kHelp, stdout);
      std::exit(0);
    } else if (arg == "--url") {
      a.url = value();
    } else if (arg == "--room") {
      a.room = value();
    } else if (arg == "--name") {
      a.name = value();
    } else if (arg == "--users") {
      a.users = static_cast<int>(number(arg, value()));
    } else if (arg == "--rate") {
      a.rate_hz = number(arg, value());
    } else if (arg == "--loop") {
      a.loop = true;
    } else if (arg == "--start-offset") {
      a.start_offset_s = number(arg, value());
    } else if (arg == "--stagger") {
      a.stagger_s = number(arg, value());
    } else if (arg == "--speed") {
      a.speed = number(arg, value());
    } else if (arg == "--spread") {
      a.spread_m = number(arg, value());
    } else if (arg == "--duration") {
      a.duration_s = number(arg, value());
    } else if (arg == "--progress") {
      a.progress_s = number(arg, value());
    } else if (arg == "--token") {
      a.token = value();
    } else if (arg == "--ca-file") {
      a.ca_file = value();
    } else if (arg == "--insecure") {
      a.insecure = true;
    } else if (arg.rfind("--", 0) == 0) {
      throw std::invalid_argument("unknown option " + arg + " (see --help)");
    } else {
      a.files.push_back(arg);
    }
  }
  if (a.files.empty())
    throw std::invalid_argument("no BVH files given (see --help)");
  if (a.users < 1 || a.users > 256)
    throw std::invalid_argument("--users must be 1..256");
  if (!(a.rate_hz >= 1.0 && a.rate_hz <= 120.0))
    throw std::invalid_argument("--rate must be 1..120");
  if (!(a.speed > 0.0))
    throw std::invalid_argument("--speed must be > 0");
  if (a.spread_m < 0.0 || a.start_offset_s < 0.0 || a.stagger_s < 0.0 || a.duration_s < 0.0) {
    throw std::invalid_argument("--spread, --start-offset, --stagger and --duration must be >= 0");
  }
  return a;
}

struct Bot {
  std::unique_ptr<embody::client::Client> client;
  std::unique_ptr<embody::replay::MocapTrack> track;
  std::uint64_t frames = 0;
  std::uint64_t disconnects = 0;
  bool ever_joined = false;
};

}  // namespace

int main(int argc, char** argv) {
  using Clock = std::chrono::steady_clock;
  Args args;
  std::vector<std::shared_ptr<const embody::replay::MocapClip>> clips;
  std::vector<Bot> bots;
  try {
    args = parse_args(argc, argv);
    clips = embody::replay::load_clips(args.files);
    for (int i = 0; i < args.users; ++i) {
      const auto index = static_cast<std::size_t>(i);
      embody::replay::TrackOptions track;
      track.loop = args.loop;
      track.speed = args.speed;
      track.start_offset_s = args.start_offset_s + args.stagger_s * i;
      track.offset_ws =
          embody::replay::grid_offset(index, static_cast<std::size_t>(args.users), args.spread_m);
      const auto& clip = clips[index % clips.size()];
      if (!args.loop)
        track.start_offset_s = std::fmod(track.start_offset_s, clip->duration_s());
      embody::client::ClientOptions options;
      options.url = args.url;
      options.room = args.room;
      options.name = args.name + "-" + std::to_string(i + 1);
      if (!args.token.empty())
        options.token = args.token;
      options.tls.ca_file = args.ca_file;
      options.tls.verify_peer = !args.insecure;
      options.backoff_seed = static_cast<std::uint64_t>(i + 1) * 7919u;
      Bot bot;
      bot.client = std::make_unique<embody::client::Client>(options);
      bot.track = std::make_unique<embody::replay::MocapTrack>(clip, track);
      bots.push_back(std::move(bot));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embody-replay: %s\n", e.what());
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  std::printf("embody-replay: %d bot(s) -> %s room '%s', %g Hz, %zu clip(s)%s\n", args.users,
              args.url.c_str(), args.room.c_str(), args.rate_hz, clips.size(),
              args.loop ? ", looping" : "");
  std::fflush(stdout);
  for (Bot& bot : bots)
    bot.client->start();

  const auto start = Clock::now();
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / args.rate_hz));
  auto next = start;
  double next_progress_s = args.progress_s;
  std::vector<embody::client::Event> events;
  while (!g_stop) {
    const double t_s = std::chrono::duration<double>(Clock::now() - start).count();
    if (args.duration_s > 0.0 && t_s >= args.duration_s)
      break;
    bool any_active = false;
    for (Bot& bot : bots) {
      const bool active = bot.track->active(t_s);
      any_active = any_active || active;
      if (active && bot.client->state() == embody::client::ClientState::kJoined) {
        bot.client->send_pose(bot.track->sample(t_s));
      }
      events.clear();
      bot.client->poll(events);
      for (const auto& event : events) {
        if (std::holds_alternative<embody::client::FrameReceived>(event)) {
          ++bot.frames;
        } else if (const auto* w = std::get_if<embody::proto::WelcomeMessage>(&event)) {
          bot.ever_joined = true;
          std::printf("[%7.2f s] %s joined as avatar %u (%zu in the room)\n", t_s,
                      bot.track->clip().name.c_str(), w->avatar_id, w->avatars.size());
        } else if (const auto* d = std::get_if<embody::client::Disconnected>(&event)) {
          ++bot.disconnects;
          std::printf("[%7.2f s] bot disconnected: code %u %s%s\n", t_s, d->close.code,
                      d->close.reason.c_str(), d->will_retry ? " (retrying)" : " (giving up)");
        } else if (const auto* err = std::get_if<embody::proto::ErrorMessage>(&event)) {
          std::printf("[%7.2f s] server error %s: %s\n", t_s,
                      std::string(embody::proto::to_string(err->code)).c_str(),
                      err->message.c_str());
        }
      }
    }
    if (!args.loop && args.duration_s == 0.0 && !any_active)
      break;
    if (args.progress_s > 0.0 && t_s >= next_progress_s) {
      next_progress_s += args.progress_s;
      int joined = 0;
      std::uint64_t poses = 0, frames = 0, disconnects = 0;
      for (const Bot& bot : bots) {
        joined += bot.client->state() == embody::client::ClientState::kJoined ? 1 : 0;
        poses += bot.client->stats().poses_sent;
        frames += bot.frames;
        disconnects += bot.disconnects;
      }
      std::printf(
          "[%7.2f s] joined %d/%d, poses sent %llu, frames received %llu, "
          "disconnects %llu\n",
          t_s, joined, args.users, static_cast<unsigned long long>(poses),
          static_cast<unsigned long long>(frames), static_cast<unsigned long long>(disconnects));
    }
    std::fflush(stdout);
    next += period;
    const auto now = Clock::now();
    if (next < now - period * 4)
      next = now;  // fell behind (suspended): do not burst
    std::this_thread::sleep_until(next);
  }
  bool any_joined = false;
  std::uint64_t frames = 0, poses = 0;
  for (Bot& bot : bots) {
    bot.client->stop();
    any_joined = any_joined || bot.ever_joined;
    frames += bot.frames;
    poses += bot.client->stats().poses_sent;
  }
  std::printf("embody-replay: done, %llu poses sent, %llu frames received\n",
              static_cast<unsigned long long>(poses), static_cast<unsigned long long>(frames));
  return any_joined ? 0 : 1;
}
