// embody-server: configuration, then either an offline replay or the live service (simulation
// hub + demo bots + network layer) until SIGINT/SIGTERM.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <thread>

#include "app/config.h"
#include "embody/motion_db/capture_database.h"
#include "net/net_server.h"
#include "net/token.h"
#include "sim/demo_bots.h"
#include "sim/hub.h"
#include "sim/log.h"
#include "sim/metrics.h"
#include "sim/recording.h"

using namespace embody::server;

namespace {

int make_token(const Config& config) {
  if (config.token_secret.empty()) {
    std::cerr << "--make-token needs --token-secret\n";
    return 2;
  }
  std::istringstream in(config.make_token);
  std::string room, user, ttl;
  std::getline(in, room, ',');
  std::getline(in, user, ',');
  std::getline(in, ttl, ',');
  const long long ttl_s = std::atoll(ttl.c_str());
  if (room.empty() || user.empty() || ttl_s <= 0) {
    std::cerr << "--make-token wants ROOM,USER,TTL_S\n";
    return 2;
  }
  const auto now = std::chrono::duration_cast<std::chrono::seconds>(
                       std::chrono::system_clock::now().time_since_epoch())
                       .count();
  std::cout << TokenVerifier(config.token_secret).sign(room, user, now + ttl_s) << "\n";
  return 0;
}

// The match gait's database from --mocap-dir and its corpus/ (start-up: about a second for the
// bundled 53 clips). Returns false when --gait match cannot have one; with --gait auto a missing
// or empty folder leaves `storage` empty (the rule gait), and says so.
bool load_motion_database(const Config& config, embody::core::MotionDatabaseStorage& storage) {
  if (config.gait == "rules")
    return true;
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::string> dirs = {config.mocap_dir};
  std::error_code ec;
  if (std::filesystem::is_directory(config.mocap_dir + "/corpus", ec))
    dirs.push_back(config.mocap_dir + "/corpus");
  std::vector<std::string> used;
  std::string error;
  try {
    storage = embody::motion_db::build_motion_database(dirs, {}, config.tick_hz, {}, &used);
    if (!embody::core::valid(storage.view()))
      error = "no readable *.bvh clips";
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (!error.empty()) {
    storage = {};
    const bool required = config.gait == "match";
    Log(required ? LogLevel::kError : LogLevel::kWarn, "motion_database_unavailable")
        .kv("mocap_dir", config.mocap_dir)
        .kv("error", error)
        .kv("gait", required ? "none: --gait rules runs without clips" : "rules");
    return !required;
  }
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                      std::chrono::steady_clock::now() - start)
                      .count();
  Log(LogLevel::kInfo, "motion_database")
      .kv("clips", used.size())
      .kv("frames", storage.poses.size())
      .kv("bytes", storage.bytes())
      .kv("search_variance_kept", static_cast<double>(storage.search_variance_kept))
      .kv("build_ms", static_cast<std::int64_t>(ms))
      .kv("gait", "match");
  return true;
}

int replay(const Config& config) {
  embody::core::MotionDatabaseStorage storage;
  if (!load_motion_database(config, storage))
    return 2;
  const embody::core::MotionDatabase db = storage.view();
  const ReplayResult r =
      replay_recording(config.replay_file, config.replay_frames_out, config.frame_debug,
                       storage.poses.empty() ? nullptr : &db);
  if (!r.error.empty()) {
    Log(LogLevel::kError, "replay_failed").kv("error", r.error);
    return 2;
  }
  Log(LogLevel::kInfo, "replay_done")
      .kv("file", config.replay_file)
      .kv("ticks", r.ticks)
      .kv("frames", r.frames)
      .kv("mismatches", r.mismatches);
  std::printf("replay: ticks=%llu frames=%llu mismatches=%llu%s\n",
              static_cast<unsigned long long>(r.ticks), static_cast<unsigned long long>(r.frames),
              static_cast<unsigned long long>(r.mismatches),
              r.mismatches == 0 ? " (bit-identical)" : "");
  return r.mismatches == 0 && r.ticks > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Config config;
  try {
    config = load_config(argc, argv);
    if (config.help) {
      std::cout << config_help();
      return 0;
    }
    if (config.version) {
      std::cout << "embody-server 0.1.0 (protocol v1)\n";
      return 0;
    }
    config.validate();
  } catch (const std::exception& e) {
    std::cerr << "embody-server: " << e.what() << "\n";
    return 2;
  }
  LogLevel level = LogLevel::kInfo;
  parse_log_level(config.log_level, level);
  set_log_level(level);
  if (!config.make_token.empty())
    return make_token(config);
  if (!config.replay_file.empty())
    return replay(config);

  embody::core::MotionDatabaseStorage motion_storage;
  if (!load_motion_database(config, motion_storage))
    return 2;
  const embody::core::MotionDatabase motion_db = motion_storage.view();
  Metrics metrics;
  HubOptions options;
  options.motion_database = motion_storage.poses.empty() ? nullptr : &motion_db;
  options.tick_hz = config.tick_hz;
  options.solve_threads = config.solve_threads;
  options.max_rooms = config.max_rooms;
  options.max_room_size = config.max_room_size;
  options.record_dir = config.record_dir;
  options.frame_debug = config.frame_debug;
  Hub hub(options, metrics);
  DemoBots bots(hub, metrics);
  if (config.demo_bots > 0) {
    std::string error;
    if (!bots.start(config.demo_bots, config.demo_room, config.mocap_dir, error)) {
      Log(LogLevel::kError, "demo_failed").kv("error", error);
      return 2;
    }
    hub.set_pre_tick([&bots](std::uint64_t tick, double t) { bots.on_tick(tick, t); });
  }
  NetServer server(config, hub, metrics);
  try {
    server.listen();
  } catch (const std::exception& e) {
    Log(LogLevel::kError, "listen_failed").kv("error", e.what());
    return 2;
  }
  hub.start();
  server.run();  // returns after SIGINT/SIGTERM once clients are closed (≤ 2 s)
  // Whatever happens next, the process is gone within 5 s of the signal.
  std::thread([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));
    Log(LogLevel::kError, "shutdown_watchdog");
    std::_Exit(1);
  }).detach();
  hub.stop();
  Log(LogLevel::kInfo, "shutdown_done")
      .kv("ticks", metrics.ticks.load())
      .kv("frames_sent", metrics.frames_sent.load());
  return 0;
}
