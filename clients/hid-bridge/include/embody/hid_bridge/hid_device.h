// Device access behind a small interface so the bridge runs without hardware: the hidapi
// implementation (hidapi_device.h) and the recorded-report player (recorded_device.h) both
// implement it. A DeviceOpener finds and opens the device a profile describes; the bridge calls it
// again and again while the device is absent, which is how a replugged device comes back.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "embody/hid_bridge/profile.h"

namespace embody::hid_bridge {

// Time source shared by the bridge and the recorded device. SteadyClock for real runs; tests use
// a manual clock whose sleep_for advances time instantly, so device loss is tested without waiting.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual double now_s() = 0;  // monotonic seconds
  virtual void sleep_for(double dt_s) = 0;
};

class SteadyClock final : public Clock {
 public:
  double now_s() override;
  void sleep_for(double dt_s) override;
};

class ManualClock final : public Clock {
 public:
  explicit ManualClock(double start_s = 0.0) : now_s_(start_s) {}
  double now_s() override { return now_s_; }
  void sleep_for(double dt_s) override { now_s_ += dt_s > 0.0 ? dt_s : 0.0; }
  void advance(double dt_s) { sleep_for(dt_s); }

 private:
  double now_s_;
};

enum class ReadStatus : std::uint8_t {
  kReport = 0,    // `size` bytes were written
  kTimeout,       // nothing arrived within the timeout
  kDisconnected,  // the device is gone; close it and ask the opener again
};
std::string_view to_string(ReadStatus status) noexcept;

struct ReadResult {
  ReadStatus status = ReadStatus::kTimeout;
  std::size_t size = 0;
};

class HidDevice {
 public:
  virtual ~HidDevice() = default;
  // Waits up to timeout_s for one input report (0: poll). Never throws.
  virtual ReadResult read(std::span<std::uint8_t> buffer, double timeout_s) noexcept = 0;
  virtual void close() noexcept = 0;
  // Path or recording name, for logs.
  virtual std::string describe() const = 0;
};

class DeviceOpener {
 public:
  virtual ~DeviceOpener() = default;
  // The first present interface matching the profile, opened (init feature reports sent), or
  // nullptr when there is none right now. Never throws.
  virtual std::unique_ptr<HidDevice> open(const Profile& profile) noexcept = 0;
};

}  // namespace embody::hid_bridge
