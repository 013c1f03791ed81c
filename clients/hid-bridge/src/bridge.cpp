#include "embody/hid_bridge/bridge.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>

namespace embody::hid_bridge {
namespace {

constexpr double kNever = -std::numeric_limits<double>::infinity();

}  // namespace

Bridge::Bridge(std::vector<BridgeDevice> devices, PoseSink& sink, Clock& clock,
               BridgeOptions options)
    : sink_(sink), clock_(clock), options_(std::move(options)), buffer_(4096) {
  start_s_ = clock_.now_s();
  next_send_s_ = start_s_;
  for (BridgeDevice& d : devices) {
    Slot s;
    s.config = std::move(d);
    s.next_open_s = start_s_;
    s.valid_at_s.fill(kNever);
    slots_.push_back(std::move(s));
  }
}

void Bridge::log(std::string_view line) const {
  if (options_.log) {
    options_.log(line);
  } else {
    std::fprintf(stderr, "hid-bridge: %.*s\n", static_cast<int>(line.size()), line.data());
  }
}

void Bridge::service(std::size_t index, double now_s) {
  Slot& s = slots_[index];
  const Profile& profile = s.config.profile;
  if (!s.device) {
    if (now_s < s.next_open_s || s.config.opener == nullptr)
      return;
    s.device = s.config.opener->open(profile);
    if (!s.device) {
      s.next_open_s = now_s + options_.reconnect_interval_s;
      return;
    }
    s.status.connected = true;
    ++s.status.opens;
    log(profile.name + ": device " + (s.status.opens > 1 ? "back" : "opened") + " (" +
        s.device->describe() + ")");
    if (options_.on_plug_change)
      options_.on_plug_change(index, now_s - start_s_, false);
  }
  for (std::size_t n = 0; n < options_.max_reports_per_step; ++n) {
    const ReadResult r = s.device->read(buffer_, 0.0);
    if (r.status == ReadStatus::kTimeout)
      break;
    if (r.status == ReadStatus::kDisconnected) {
      s.device->close();
      s.device.reset();
      s.status.connected = false;
      ++s.status.losses;
      s.valid_at_s.fill(kNever);
      for (PointSample& p : s.latest_ts)
        p.valid = false;
      s.next_open_s = now_s + options_.reconnect_interval_s;
      log(profile.name + ": device lost; its points are invalid until it comes back");
      if (options_.on_plug_change)
        options_.on_plug_change(index, now_s - start_s_, true);
      return;
    }
    const std::span<const std::uint8_t> report(buffer_.data(), r.size);
    if (options_.on_report)
      options_.on_report(index, clock_.now_s() - start_s_, report);
    PointSamples decoded;
    switch (decode_report(profile, report, decoded)) {
      case ReportStatus::kOk:
        break;
      case ReportStatus::kWrongReportId:
        ++s.status.other_reports;
        continue;
      case ReportStatus::kTooShort:
        ++s.status.bad_reports;
        continue;
    }
    ++s.status.reports;
    for (std::size_t i = 0; i < kPointCount; ++i) {
      if (!profile.points[i].present)
        continue;
      s.latest_ts[i] = decoded[i];
      s.valid_at_s[i] = decoded[i].valid ? now_s : kNever;
    }
  }
}

proto::PoseMessage Bridge::current_pose() {
  const double now = clock_.now_s();
  proto::PoseMessage pose;
  pose.seq = seq_;
  pose.client_time_s = std::max(0.0, now - start_s_);
  for (std::size_t i = 0; i < kPointCount; ++i) {
    for (const Slot& s : slots_) {
      if (!s.config.profile.points[i].present || !s.latest_ts[i].valid)
        continue;
      if (now - s.valid_at_s[i] > s.config.profile.timeout_s)
        continue;
      const PointSample ws =
          s.config.calibration ? s.config.calibration->apply(i, s.latest_ts[i]) : s.latest_ts[i];
      proto::DevicePose& out = pose.devices[i];
      out.position_ws = {ws.position_ts.x, ws.position_ts.y, ws.position_ts.z};
      out.orientation_ws = {ws.orientation_ts.x, ws.orientation_ts.y, ws.orientation_ts.z,
                            ws.orientation_ts.w};
      pose.valid_mask = static_cast<std::uint8_t>(pose.valid_mask | (1u << i));
      break;  // the first device that tracks the point wins
    }
  }
  return pose;
}

std::vector<StandingSample> Bridge::standing_samples() {
  const double now = clock_.now_s();
  std::vector<StandingSample> out;
  for (const Slot& s : slots_) {
    StandingSample sample;
    sample.profile = s.config.profile.name;
    sample.points = s.latest_ts;
    for (std::size_t i = 0; i < kPointCount; ++i) {
      if (now - s.valid_at_s[i] > s.config.profile.timeout_s)
        sample.points[i].valid = false;
    }
    out.push_back(std::move(sample));
  }
  return out;
}

void Bridge::set_calibration(std::size_t device, std::optional<DeviceCalibration> calibration) {
  slots_[device].config.calibration = std::move(calibration);
}

void Bridge::step() {
  const double now = clock_.now_s();
  for (std::size_t i = 0; i < slots_.size(); ++i)
    service(i, now);
  if (now >= next_send_s_) {
    ++seq_;
    sink_.send_pose(current_pose());
    const double period = 1.0 / options_.send_rate_hz;
    next_send_s_ += period;
    if (next_send_s_ < now)
      next_send_s_ = now + period;  // fell behind: do not burst
  }
}

void Bridge::run(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) {
    step();
    const double wait = std::min(0.001, std::max(0.0, next_send_s_ - clock_.now_s()));
    clock_.sleep_for(wait > 0.0 ? wait : 0.0005);
  }
}

}  // namespace embody::hid_bridge
