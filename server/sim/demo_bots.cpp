#include "sim/demo_bots.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "embody/core/solver_params.h"
#include "embody/mocap/bvh.h"
#include "embody/mocap/capture.h"
#include "embody/proto/binary.h"
#include "sim/log.h"

namespace embody::server {

bool DemoBots::load_clip(const std::string& path, Clip& out, std::string& error) {
  mocap::CaptureOptions options;
  options.tick_hz = kClipHz;
  mocap::Capture capture;
  try {
    capture = mocap::load_capture(mocap::read_bvh_file(path), path, options);
  } catch (const std::exception& e) {
    error = e.what();
    return false;
  }
  if (capture.tracking.size() < 2) {
    error = path + ": clip is too short";
    return false;
  }
  glm::dvec3 centre(0.0);
  for (const mocap::TrackedTick& tick : capture.tracking)
    centre += tick.hmd.position;
  centre /= static_cast<double>(capture.tracking.size());
  centre.y = 0.0;  // the reader already puts the floor at y = 0
  // The captured wrists are where the solved ones must be: the controllers' grips sit behind them.
  const double grip_to_wrist_m = core::SolverParams::embody().grip_to_wrist_m;
  out.position_ws.resize(capture.tracking.size());
  out.orientation_ws.resize(capture.tracking.size());
  for (std::size_t t = 0; t < capture.tracking.size(); ++t) {
    const mocap::TrackedTick& tick = capture.tracking[t];
    const mocap::DevicePose devices[3] = {
        tick.hmd, mocap::controller_from_wrist(tick.left, grip_to_wrist_m),
        mocap::controller_from_wrist(tick.right, grip_to_wrist_m)};
    for (std::size_t d = 0; d < 3; ++d) {
      out.position_ws[t][d] = glm::vec3(devices[d].position - centre);
      out.orientation_ws[t][d] = glm::normalize(glm::quat(devices[d].rotation));
    }
  }
  return true;
}

bool DemoBots::start(int count, const std::string& room, const std::string& mocap_dir,
                     std::string& error) {
  for (const auto& f : mocap::list_bvh_files(mocap_dir)) {
    Clip clip;
    std::string why;
    if (load_clip(f, clip, why)) {
      clips_.push_back(std::move(clip));
    } else {
      Log(LogLevel::kWarn, "demo_clip_skipped").kv("file", f).kv("error", why);
    }
  }
  if (clips_.empty()) {
    error = "no usable .bvh clip in '" + mocap_dir + "'";
    return false;
  }
  const int columns = std::max(1, static_cast<int>(std::ceil(std::sqrt(double(count)))));
  bots_.resize(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    Bot& b = bots_[static_cast<std::size_t>(i)];
    b.clip = static_cast<std::size_t>(i) % clips_.size();
    b.phase_s = 0.37 * i;
    b.offset_x = 2.0f * static_cast<float>(i % columns - columns / 2);
    b.offset_z = 2.0f * static_cast<float>(i / columns - columns / 2);
    JoinRequest request;
    request.room = room;
    request.name = "bot-" + std::to_string(i + 1);
    request.profile.sex = (i % 2 == 0) ? proto::Sex::kMale : proto::Sex::kFemale;
    request.profile.mass_kg = 60.f + static_cast<float>(i % 5) * 5.f;
    if (hub_.join(request, {}, b.slot) != JoinError::kNone) {
      error = "demo room '" + room + "' is full";
      bots_.resize(static_cast<std::size_t>(i));
      return false;
    }
  }
  Log(LogLevel::kInfo, "demo_started")
      .kv("bots", count)
      .kv("room", room)
      .kv("clips", clips_.size());
  return true;
}

void DemoBots::on_tick(std::uint64_t, double time_s) {
  std::array<std::uint8_t, proto::kPoseBinaryBytes> bytes{};
  for (Bot& b : bots_) {
    const Clip& clip = clips_[b.clip];
    // Ping-pong through the clip so the motion never jumps at the loop point.
    const std::size_t samples = clip.position_ws.size();
    const double n = static_cast<double>(samples - 1);
    const double pos = std::fmod((time_s + b.phase_s) * kClipHz, 2.0 * n);
    const std::size_t index =
        std::min(static_cast<std::size_t>(pos <= n ? pos : 2.0 * n - pos), samples - 1);
    proto::PoseMessage pose;
    pose.seq = ++b.seq;
    pose.client_time_s = time_s;
    pose.valid_mask = 0b111;
    for (std::size_t d = 0; d < 3; ++d) {
      const glm::vec3 p = clip.position_ws[index][d] + glm::vec3(b.offset_x, 0.f, b.offset_z);
      const glm::quat& q = clip.orientation_ws[index][d];
      pose.devices[d].position_ws = {p.x, p.y, p.z};
      pose.devices[d].orientation_ws = {q.x, q.y, q.z, q.w};
    }
    // The normal input path: wire bytes in, the same checks as a socket's poses.
    if (!proto::encode_pose_binary(pose, bytes).ok())
      continue;
    proto::PoseMessage decoded;
    const PoseCheck check = b.guard.check_binary(bytes, time_s, decoded);
    if (check.verdict == PoseVerdict::kAccepted) {
      metrics_.poses_accepted.fetch_add(1, std::memory_order_relaxed);
      b.slot->post(decoded);
    } else {
      metrics_.poses_rejected.add(check.reason);
    }
  }
}

void DemoBots::stop() {
  for (Bot& b : bots_)
    hub_.leave(b.slot);
  bots_.clear();
}

}  // namespace embody::server
