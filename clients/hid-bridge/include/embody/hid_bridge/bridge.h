// The bridge: opens the devices the profiles describe, drains their reports, decodes and
// calibrates them, merges the points of every device into one pose and hands it to a PoseSink at a
// fixed rate. A point is invalid when its device has not given a valid sample for the profile's
// timeout_s, or right away when the device reports it untracked or disappears. A device that
// disappears is reopened every reconnect_interval_s until it is back.
//
// Single-threaded: step() does one round of work and never blocks beyond a poll; run() loops it.
// Time comes from a Clock, so tests drive it with a ManualClock.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "embody/hid_bridge/calibration.h"
#include "embody/hid_bridge/hid_device.h"
#include "embody/hid_bridge/pose_sink.h"
#include "embody/hid_bridge/profile.h"
#include "embody/hid_bridge/report_decoder.h"

namespace embody::hid_bridge {

struct BridgeDevice {
  Profile profile;
  DeviceOpener* opener = nullptr;                // not owned; outlives the bridge
  std::optional<DeviceCalibration> calibration;  // absent: tracking space is world space
};

struct BridgeOptions {
  double send_rate_hz = 60.0;                 // poses per second (the protocol allows up to 120)
  double reconnect_interval_s = 0.5;          // how often an absent device is looked for
  std::size_t max_reports_per_step = 256;     // bound on one device's drain per step
  std::function<void(std::string_view)> log;  // default: stderr
  // Called with every raw report (for --record): device index, seconds since start, bytes.
  std::function<void(std::size_t, double, std::span<const std::uint8_t>)> on_report;
  // Called when a device disappears (true) or is opened again (false), for --record.
  std::function<void(std::size_t, double, bool)> on_plug_change;
};

struct DeviceStatus {
  bool connected = false;
  std::uint64_t opens = 0;          // successful opens (1 + reconnects)
  std::uint64_t losses = 0;         // disconnects seen
  std::uint64_t reports = 0;        // decoded reports
  std::uint64_t bad_reports = 0;    // too short
  std::uint64_t other_reports = 0;  // other report ids (ignored)
};

class Bridge {
 public:
  Bridge(std::vector<BridgeDevice> devices, PoseSink& sink, Clock& clock, BridgeOptions options);

  // Opens absent devices when due, drains every open device, and sends a pose when due.
  void step();
  // Loops step() until `stop` is true, sleeping briefly between rounds.
  void run(const std::atomic<bool>& stop);

  // The pose that would be sent now (world space, validity from freshness).
  proto::PoseMessage current_pose();
  // The latest samples of every device in tracking space (for calibration).
  std::vector<StandingSample> standing_samples();
  void set_calibration(std::size_t device, std::optional<DeviceCalibration> calibration);

  std::size_t device_count() const noexcept { return slots_.size(); }
  const DeviceStatus& status(std::size_t device) const { return slots_[device].status; }
  std::uint32_t poses_sent() const noexcept { return seq_; }

 private:
  struct Slot {
    BridgeDevice config;
    std::unique_ptr<HidDevice> device;
    double next_open_s = 0.0;
    PointSamples latest_ts{};                      // last decoded sample per point (tracking space)
    std::array<double, kPointCount> valid_at_s{};  // when latest_ts[i] was valid last
    DeviceStatus status;
  };

  void service(std::size_t index, double now_s);
  void log(std::string_view line) const;

  std::vector<Slot> slots_;
  PoseSink& sink_;
  Clock& clock_;
  BridgeOptions options_;
  double start_s_;
  double next_send_s_;
  std::uint32_t seq_ = 0;
  std::vector<std::uint8_t> buffer_;
};

}  // namespace embody::hid_bridge
