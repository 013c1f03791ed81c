#include "embody/hid_bridge/recorded_device.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace embody::hid_bridge {
namespace {

// Playback position: cycle number (for --loop) and event index within the recording.
class RecordedDevice final : public HidDevice {
 public:
  RecordedDevice(const Recording& recording, Clock& clock, double start_s, bool loop, double now_s)
      : recording_(recording), clock_(clock), start_s_(start_s), loop_(loop) {
    // Start at the first event not yet due: a device opened mid-recording only sees what follows.
    while (has_event() && event_time() < now_s - start_s_)
      advance();
  }

  ReadResult read(std::span<std::uint8_t> buffer, double timeout_s) noexcept override {
    if (unplugged_)
      return {ReadStatus::kDisconnected, 0};
    const double deadline = clock_.now_s() + std::max(0.0, timeout_s);
    for (;;) {
      const double t = clock_.now_s() - start_s_;
      while (has_event() && event_time() <= t) {
        const RecordedEvent& e = recording_.events[index_];
        advance();
        if (e.kind == RecordedEvent::Kind::kUnplug) {
          unplugged_ = true;
          return {ReadStatus::kDisconnected, 0};
        }
        if (e.kind == RecordedEvent::Kind::kReport) {
          const std::size_t n = std::min(buffer.size(), e.bytes.size());
          std::copy_n(e.bytes.begin(), n, buffer.begin());
          return {ReadStatus::kReport, n};
        }
      }
      const double now = clock_.now_s();
      if (now >= deadline)
        return {ReadStatus::kTimeout, 0};
      double wait = deadline - now;
      if (has_event())
        wait = std::min(wait, std::max(0.0, event_time() - t));
      // Never spin: a due event is handled above, so wait is > 0 unless the deadline passed.
      clock_.sleep_for(std::max(wait, 1e-4));
    }
  }

  void close() noexcept override { unplugged_ = true; }
  std::string describe() const override { return "recording:" + recording_.name; }

 private:
  bool has_event() const noexcept {
    return index_ < recording_.events.size() && (loop_ || cycle_ == 0) &&
           !(loop_ && recording_.duration_s <= 0.0);
  }
  double event_time() const noexcept {
    return recording_.events[index_].t_s + static_cast<double>(cycle_) * recording_.duration_s;
  }
  void advance() noexcept {
    if (++index_ == recording_.events.size() && loop_) {
      index_ = 0;
      ++cycle_;
    }
  }

  const Recording& recording_;
  Clock& clock_;
  double start_s_;
  bool loop_;
  std::size_t index_ = 0;
  std::uint64_t cycle_ = 0;
  bool unplugged_ = false;
};

[[noreturn]] void fail(std::string_view source, std::size_t line, const std::string& reason) {
  throw RecordingError(std::string(source) + ":" + std::to_string(line) + ": " + reason);
}

}  // namespace

Recording parse_recording(std::string_view text, std::string_view source) {
  Recording rec;
  rec.name = std::string(source);
  std::istringstream in{std::string(text)};
  std::string line;
  std::size_t line_no = 0;
  bool magic = false;
  bool have_end = false;
  double last_t = 0.0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    if (!magic) {
      if (line != kRecordingMagic) {
        fail(source, line_no, "first line must be \"" + std::string(kRecordingMagic) + "\"");
      }
      magic = true;
      continue;
    }
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#')
      continue;
    if (have_end)
      fail(source, line_no, "nothing may follow the \"end\" line");
    std::istringstream fields(line);
    std::string t_text;
    fields >> t_text;
    double t = 0.0;
    try {
      std::size_t used = 0;
      t = std::stod(t_text, &used);
      if (used != t_text.size())
        throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      fail(source, line_no, "expected a time in seconds, got \"" + t_text + "\"");
    }
    if (!std::isfinite(t) || t < 0.0)
      fail(source, line_no, "time must be finite and >= 0");
    if (t < last_t)
      fail(source, line_no, "times must not decrease");
    last_t = t;
    std::string word;
    fields >> word;
    RecordedEvent e;
    e.t_s = t;
    if (word == "unplug" || word == "plug" || word == "end") {
      std::string extra;
      if (fields >> extra)
        fail(source, line_no, "unexpected \"" + extra + "\" after " + word);
      if (word == "end") {
        rec.duration_s = t;
        have_end = true;
        continue;
      }
      e.kind = word == "unplug" ? RecordedEvent::Kind::kUnplug : RecordedEvent::Kind::kPlug;
    } else {
      do {
        if (word.size() != 2 ||
            word.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
          fail(source, line_no, "expected a byte as two hex digits, got \"" + word + "\"");
        }
        e.bytes.push_back(static_cast<std::uint8_t>(std::stoul(word, nullptr, 16)));
      } while (fields >> word);
      if (e.bytes.empty())
        fail(source, line_no, "a report needs at least one byte");
      if (e.bytes.size() > kMaxReportBytes)
        fail(source, line_no, "report longer than 4096 bytes");
    }
    rec.events.push_back(std::move(e));
  }
  if (!magic)
    fail(source, 1, "empty file; first line must be \"" + std::string(kRecordingMagic) + "\"");
  if (!have_end)
    rec.duration_s = last_t;
  return rec;
}

Recording load_recording(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw RecordingError(path.string() + ": cannot be opened for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_recording(text.str(), path.string());
}

std::string format_recording_line(double t_s, std::span<const std::uint8_t> bytes) {
  char head[32];
  std::snprintf(head, sizeof head, "%.6f", t_s);
  std::string out(head);
  static constexpr char kHex[] = "0123456789abcdef";
  for (std::uint8_t b : bytes) {
    out.push_back(' ');
    out.push_back(kHex[b >> 4]);
    out.push_back(kHex[b & 15]);
  }
  out.push_back('\n');
  return out;
}

RecordedOpener::RecordedOpener(Recording recording, Clock& clock, double start_s, bool loop)
    : recording_(std::move(recording)), clock_(clock), start_s_(start_s), loop_(loop) {}

bool RecordedOpener::plugged_at(double t_s) const noexcept {
  if (loop_ && recording_.duration_s > 0.0)
    t_s = std::fmod(t_s, recording_.duration_s);
  bool plugged = true;
  for (const RecordedEvent& e : recording_.events) {
    if (e.t_s > t_s)
      break;
    if (e.kind == RecordedEvent::Kind::kUnplug)
      plugged = false;
    if (e.kind == RecordedEvent::Kind::kPlug)
      plugged = true;
  }
  return plugged;
}

std::unique_ptr<HidDevice> RecordedOpener::open(const Profile& /*profile*/) noexcept {
  const double now = clock_.now_s();
  if (!plugged_at(now - start_s_))
    return nullptr;
  try {
    return std::make_unique<RecordedDevice>(recording_, clock_, start_s_, loop_, now);
  } catch (...) {
    return nullptr;
  }
}

}  // namespace embody::hid_bridge
