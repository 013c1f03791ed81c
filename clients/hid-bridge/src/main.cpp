// embody-hid-bridge: HID trackers -> one user in an Embody room. README.md is the manual.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "client_sink.h"
#include "embody/client/cli.h"
#include "embody/hid_bridge/bridge.h"
#include "embody/hid_bridge/calibration.h"
#include "embody/hid_bridge/device_list.h"
#include "embody/hid_bridge/hidapi_device.h"
#include "embody/hid_bridge/profile.h"
#include "embody/hid_bridge/recorded_device.h"
#include "embody/proto/text.h"

namespace {

using namespace embody::hid_bridge;

std::atomic<bool> g_stop{false};
std::atomic<bool> g_recalibrate{false};

void on_stop_signal(int) {
  g_stop.store(true);
}
void on_recalibrate_signal(int) {
  g_recalibrate.store(true);
}

constexpr const char* kUsage = R"(usage:
  embody-hid-bridge --list [--profiles DIR]
  embody-hid-bridge [options] [--device PROFILE[=RECORDING.hidrec]]...
  embody-hid-bridge --calibrate --calibration FILE [options] [--device ...]...

Devices: each --device names a profile (its "name", or a path to a .json) and optionally a
recording to play instead of the hardware. Without --device, every profile that matches a
present HID interface is used.

Options:
  --profiles DIR        profile directory (default: the installed profiles/)
  --url URL             server endpoint (default ws://127.0.0.1:8080/v1/avatar)
  --room ROOM           room to join (default lobby)
  --name NAME           display name (default hid-bridge)
  --token TOKEN         join token
  --height M            the user's height in metres (default: measured from the HMD by the server)
  --sex female|male     body profile (default female)
  --mass KG             body mass (default 70)
  --rate HZ             poses per second, 1-120 (default 60)
  --calibration FILE    apply the offsets in FILE (written by --calibrate)
  --calibrate           stand in the standing pose (README.md); after --wait seconds the offsets
                        are computed, written to --calibration FILE, and the program exits
  --eye-height M        with --calibrate: put the HMD at this height (default: trust the device)
  --wait S              with --calibrate: seconds before the pose is taken (default 3)
  --loop                loop recordings
  --record FILE         write every raw report of the first device to FILE (.hidrec)
  --dry-run             print poses as JSON lines instead of connecting to a server
  --duration S          exit after S seconds (default: run until SIGINT/SIGTERM)
While running, SIGUSR1 recalibrates from the current pose (saved to --calibration FILE if given)
and asks the server to re-measure the user.
)";

struct Args {
  bool list = false, calibrate = false, loop = false, dry_run = false;
  std::string profiles_dir;
  std::string url = "ws://127.0.0.1:8080/v1/avatar", room = "lobby", name = "hid-bridge";
  std::optional<std::string> token;
  embody::proto::BodyProfile body;
  double rate_hz = 60.0;
  std::string calibration_file, record_file;
  std::optional<float> eye_height_m;
  double wait_s = 3.0;
  std::optional<double> duration_s;
  std::vector<std::string> devices;
};

[[noreturn]] void usage_error(const std::string& why) {
  std::fprintf(stderr, "embody-hid-bridge: %s\n\n%s", why.c_str(), kUsage);
  std::exit(2);
}

double to_number(const std::string& flag, const std::string& text) {
  try {
    return embody::client::cli::number(flag, text);
  } catch (const std::invalid_argument& e) {
    usage_error(e.what());
  }
}

Args parse_args(int argc, char** argv) {
  Args a;
  if (const char* env = std::getenv("EMBODY_HID_PROFILES"))
    a.profiles_dir = env;
  if (a.profiles_dir.empty())
    a.profiles_dir = EMBODY_HID_PROFILES_DIR;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      try {
        return embody::client::cli::value_after(argc, argv, i, arg);
      } catch (const std::invalid_argument& e) {
        usage_error(e.what());
      }
    };
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (arg == "--list") {
      a.list = true;
    } else if (arg == "--calibrate") {
      a.calibrate = true;
    } else if (arg == "--loop") {
      a.loop = true;
    } else if (arg == "--dry-run") {
      a.dry_run = true;
    } else if (arg == "--profiles") {
      a.profiles_dir = value();
    } else if (arg == "--url") {
      a.url = value();
    } else if (arg == "--room") {
      a.room = value();
    } else if (arg == "--name") {
      a.name = value();
    } else if (arg == "--token") {
      a.token = value();
    } else if (arg == "--height") {
      a.body.height_m = static_cast<float>(to_number(arg, value()));
    } else if (arg == "--mass") {
      a.body.mass_kg = static_cast<float>(to_number(arg, value()));
    } else if (arg == "--sex") {
      const std::string sex = value();
      if (sex != "female" && sex != "male")
        usage_error("--sex must be female or male");
      a.body.sex = sex == "male" ? embody::proto::Sex::kMale : embody::proto::Sex::kFemale;
    } else if (arg == "--rate") {
      a.rate_hz = to_number(arg, value());
      if (!(a.rate_hz >= 1.0 && a.rate_hz <= 120.0))
        usage_error("--rate must be in [1, 120]");
    } else if (arg == "--calibration") {
      a.calibration_file = value();
    } else if (arg == "--eye-height") {
      a.eye_height_m = static_cast<float>(to_number(arg, value()));
    } else if (arg == "--wait") {
      a.wait_s = to_number(arg, value());
    } else if (arg == "--duration") {
      a.duration_s = to_number(arg, value());
    } else if (arg == "--record") {
      a.record_file = value();
    } else if (arg == "--device") {
      a.devices.push_back(value());
    } else {
      usage_error("unknown argument \"" + arg + "\"");
    }
  }
  if (a.calibrate && a.calibration_file.empty())
    usage_error("--calibrate needs --calibration FILE");
  return a;
}

class PrintSink final : public PoseSink {
 public:
  void send_pose(const embody::proto::PoseMessage& pose) noexcept override {
    const std::string text = embody::proto::to_text(pose);
    std::printf("%s\n", text.c_str());
    std::fflush(stdout);
  }
};

class NullSink final : public PoseSink {
 public:
  void send_pose(const embody::proto::PoseMessage&) noexcept override {}
};

int run(const Args& args) {
  std::vector<Profile> profiles;
  try {
    profiles = load_profile_dir(args.profiles_dir);
  } catch (const ProfileError& e) {
    std::fprintf(stderr, "embody-hid-bridge: %s\n", e.what());
    return 1;
  }
  HidapiLibrary hidapi;
  if (!hidapi.ok())
    std::fprintf(stderr, "embody-hid-bridge: hid_init failed\n");

  if (args.list) {
    std::fputs(list_devices(profiles, args.profiles_dir).c_str(), stdout);
    return 0;
  }

  SteadyClock clock;
  HidapiOpener hidapi_opener;
  std::vector<std::unique_ptr<RecordedOpener>> recorded;
  std::vector<BridgeDevice> devices;
  auto find_profile = [&](const std::string& name) -> Profile {
    if (name.size() > 5 && name.substr(name.size() - 5) == ".json")
      return load_profile_file(name);
    for (const Profile& p : profiles) {
      if (p.name == name)
        return p;
    }
    throw ProfileError(args.profiles_dir, "(name)", "no profile named \"" + name + "\"");
  };
  try {
    for (const std::string& spec : args.devices) {
      const std::size_t eq = spec.find('=');
      BridgeDevice d;
      d.profile = find_profile(spec.substr(0, eq));
      if (eq == std::string::npos) {
        d.opener = &hidapi_opener;
      } else {
        recorded.push_back(std::make_unique<RecordedOpener>(load_recording(spec.substr(eq + 1)),
                                                            clock, clock.now_s(), args.loop));
        d.opener = recorded.back().get();
      }
      devices.push_back(std::move(d));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embody-hid-bridge: %s\n", e.what());
    return 1;
  }
  if (devices.empty()) {
    const std::vector<HidDeviceInfo> present = enumerate_hid_devices();
    for (const Profile& p : profiles) {
      for (const HidDeviceInfo& info : present) {
        if (matches(p.match, info)) {
          devices.push_back(BridgeDevice{p, &hidapi_opener, std::nullopt});
          break;
        }
      }
    }
    if (devices.empty()) {
      std::fprintf(stderr,
                   "embody-hid-bridge: no present HID device matches a profile (see --list); "
                   "name one with --device PROFILE to wait for it\n");
      return 1;
    }
  }
  std::error_code exists_error;
  if (!args.calibrate && !args.calibration_file.empty() &&
      !std::filesystem::exists(args.calibration_file, exists_error)) {
    std::fprintf(stderr,
                 "embody-hid-bridge: %s does not exist yet: running uncalibrated (SIGUSR1 "
                 "calibrates and writes it)\n",
                 args.calibration_file.c_str());
  } else if (!args.calibrate && !args.calibration_file.empty()) {
    try {
      for (const DeviceCalibration& c : load_calibration(args.calibration_file)) {
        for (BridgeDevice& d : devices) {
          if (d.profile.name == c.profile)
            d.calibration = c;
        }
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "embody-hid-bridge: %s\n", e.what());
      return 1;
    }
  }

  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGUSR1, on_recalibrate_signal);

  std::ofstream record;
  BridgeOptions options;
  options.send_rate_hz = args.rate_hz;
  if (!args.record_file.empty()) {
    record.open(args.record_file);
    if (!record) {
      std::fprintf(stderr, "embody-hid-bridge: cannot write %s\n", args.record_file.c_str());
      return 1;
    }
    record << kRecordingMagic << "\n# recorded by embody-hid-bridge --record, profile "
           << devices[0].profile.name << "\n";
    options.on_report = [&record](std::size_t device, double t, std::span<const std::uint8_t> b) {
      if (device == 0)
        record << format_recording_line(t, b);
    };
    options.on_plug_change = [&record, lost = false](std::size_t device, double t,
                                                     bool now_lost) mutable {
      if (device != 0 || now_lost == lost)
        return;  // the first open is not a "plug"
      lost = now_lost;
      char line[48];
      std::snprintf(line, sizeof line, "%.6f %s\n", t, now_lost ? "unplug" : "plug");
      record << line;
    };
  }

  CalibrationOptions cal_options;
  cal_options.eye_height_m = args.eye_height_m;

  if (args.calibrate) {
    NullSink sink;
    Bridge bridge(std::move(devices), sink, clock, options);
    std::fprintf(stderr,
                 "Stand upright, look straight ahead, arms at your sides, controllers pointing "
                 "forward. Taking the pose in %.1f s...\n",
                 args.wait_s);
    const double until = clock.now_s() + args.wait_s;
    while (!g_stop && clock.now_s() < until) {
      bridge.step();
      clock.sleep_for(0.001);
    }
    const CalibrationResult r = calibrate_standing(bridge.standing_samples(), cal_options);
    if (!r.ok()) {
      std::fprintf(stderr, "embody-hid-bridge: calibration failed: %s\n", r.error.c_str());
      return 1;
    }
    try {
      save_calibration(args.calibration_file, r.devices);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "embody-hid-bridge: %s\n", e.what());
      return 1;
    }
    std::fprintf(stderr, "Calibration written to %s\n", args.calibration_file.c_str());
    return 0;
  }

  std::unique_ptr<ClientSink> client_sink;
  PrintSink print_sink;
  PoseSink* sink = &print_sink;
  if (!args.dry_run) {
    embody::client::ClientOptions co;
    co.url = args.url;
    co.room = args.room;
    co.name = args.name;
    co.token = args.token;
    co.profile = args.body;
    try {
      client_sink = std::make_unique<ClientSink>(co);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "embody-hid-bridge: %s\n", e.what());
      return 1;
    }
    client_sink->start();
    sink = client_sink.get();
  }
  Bridge bridge(std::move(devices), *sink, clock, options);
  const double end_s = args.duration_s ? clock.now_s() + *args.duration_s : 0.0;
  while (!g_stop.load()) {
    bridge.step();
    if (client_sink)
      client_sink->pump();
    if (g_recalibrate.exchange(false)) {
      for (std::size_t i = 0; i < bridge.device_count(); ++i)
        bridge.set_calibration(i, std::nullopt);
      const CalibrationResult r = calibrate_standing(bridge.standing_samples(), cal_options);
      if (!r.ok()) {
        std::fprintf(stderr, "hid-bridge: calibration failed: %s\n", r.error.c_str());
      } else {
        for (std::size_t i = 0; i < r.devices.size(); ++i)
          bridge.set_calibration(i, r.devices[i]);
        if (!args.calibration_file.empty()) {
          try {
            save_calibration(args.calibration_file, r.devices);
          } catch (const std::exception& e) {
            std::fprintf(stderr, "hid-bridge: %s\n", e.what());
          }
        }
        if (client_sink)
          client_sink->client().send_calibrate(embody::proto::CalibrateMessage{});
        std::fprintf(stderr, "hid-bridge: recalibrated\n");
      }
    }
    if (args.duration_s && clock.now_s() >= end_s)
      break;
    clock.sleep_for(0.001);
  }
  if (client_sink)
    client_sink->stop();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(parse_args(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embody-hid-bridge: %s\n", e.what());
    return 1;
  }
}
