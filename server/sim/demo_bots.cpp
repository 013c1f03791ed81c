#include "sim/demo_bots.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "embody/proto/binary.h"
#include "sim/log.h"

namespace embody::server {

bool DemoBots::start(int count, const std::string& room, const std::string& mocap_dir,
                     std::string& error) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(mocap_dir, ec)) {
    if (entry.path().extension() == ".bvh")
      files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    TrackedClip clip;
    std::string why;
    if (load_tracked_clip(f, clip, why)) {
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
    const TrackedClip& clip = clips_[b.clip];
    // Ping-pong through the clip so the motion never jumps at the loop point.
    const double n = static_cast<double>(clip.samples.size() - 1);
    const double pos = std::fmod((time_s + b.phase_s) / clip.frame_time_s, 2.0 * n);
    const auto index = static_cast<std::size_t>(pos <= n ? pos : 2.0 * n - pos);
    const TrackedSample& s = clip.samples[std::min(index, clip.samples.size() - 1)];
    proto::PoseMessage pose;
    pose.seq = ++b.seq;
    pose.client_time_s = time_s;
    pose.valid_mask = 0b111;
    for (std::size_t d = 0; d < 3; ++d) {
      const glm::vec3 p = s.position_ws[d] + glm::vec3(b.offset_x, 0.f, b.offset_z);
      const glm::quat& q = s.orientation_ws[d];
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
