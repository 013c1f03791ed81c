// Recorded HID reports played back as a device, so the whole bridge runs in tests and demos
// without hardware. The recording format (".hidrec", README.md "Recording format") is text:
//
//   embody-hidrec 1                 first line: magic and version
//   # comment                        blank lines and '#' lines are ignored
//   0.000 01 01 00 07 00 00 ...      <t_s> then the report bytes in hex, as hid_read returned them
//   2.000 unplug                     the device disappears at t (reads fail; it cannot be opened)
//   3.500 plug                       ... and is back at t
//   6.000 end                        optional: the recording's length (for --loop); default: the
//                                    last event's time
//
// Times are seconds from the start of playback, non-decreasing. A recording can be made from a real
// device with `embody-hid-bridge --record FILE`.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "embody/hid_bridge/hid_device.h"

namespace embody::hid_bridge {

inline constexpr std::string_view kRecordingMagic = "embody-hidrec 1";
inline constexpr std::size_t kMaxReportBytes = 4096;

struct RecordedEvent {
  enum class Kind : std::uint8_t { kReport, kUnplug, kPlug };
  double t_s = 0.0;
  Kind kind = Kind::kReport;
  std::vector<std::uint8_t> bytes;  // kReport only
};

struct Recording {
  std::string name;  // file name, for logs
  std::vector<RecordedEvent> events;
  double duration_s = 0.0;
};

// Thrown by parse_recording/load_recording (start-up only): what() reads "file:line: reason".
class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

Recording parse_recording(std::string_view text, std::string_view source);
Recording load_recording(const std::filesystem::path& path);
// One report line of the format, with a trailing newline ("1.234567 01 ff ...\n").
std::string format_recording_line(double t_s, std::span<const std::uint8_t> bytes);

// Opens the recording as a device. Playback time 0 is `start_s` on `clock`. With `loop`, playback
// repeats every duration_s. The recording's plug state decides whether open() succeeds.
class RecordedOpener final : public DeviceOpener {
 public:
  RecordedOpener(Recording recording, Clock& clock, double start_s, bool loop);
  std::unique_ptr<HidDevice> open(const Profile& profile) noexcept override;

  // Whether the device is plugged in at playback time t (seconds since start_s).
  bool plugged_at(double t_s) const noexcept;

 private:
  Recording recording_;
  Clock& clock_;
  double start_s_;
  bool loop_;
};

}  // namespace embody::hid_bridge
