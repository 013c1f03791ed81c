#include "embody/replay/mocap_track.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "embody/mocap/bvh.h"
#include "embody/mocap/capture.h"

namespace embody::replay {

namespace {

proto::Quat to_proto(const glm::dquat& q_in) {
  const glm::dquat q = glm::normalize(q_in);
  return proto::Quat{static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.z),
                     static_cast<float>(q.w)};
}

glm::quat to_glm(const proto::Quat& q) {
  return glm::quat(q.w, q.x, q.y, q.z);
}

proto::Quat from_glm(const glm::quat& q) {
  return proto::Quat{q.x, q.y, q.z, q.w};
}

}  // namespace

double MocapClip::duration_s() const {
  return samples.size() < 2 ? 0.0 : static_cast<double>(samples.size() - 1) / sample_hz;
}

std::vector<std::string> list_bvh_files(const std::string& dir) {
  return mocap::list_bvh_files(dir);
}

std::vector<std::shared_ptr<const MocapClip>> load_clips(const std::vector<std::string>& paths,
                                                         double sample_hz) {
  std::vector<std::shared_ptr<const MocapClip>> clips;
  for (const std::string& path : paths) {
    const std::string name = std::filesystem::path(path).stem().string();
    mocap::CaptureOptions options;
    options.tick_hz = sample_hz;
    mocap::Capture capture;
    try {
      capture = mocap::load_capture(mocap::read_bvh_file(path), name, options);
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ": " + e.what());
    }
    if (capture.tracking.size() < 2)
      throw std::runtime_error(path + ": clip is too short");
    auto clip = std::make_shared<MocapClip>();
    clip->name = name;
    clip->sample_hz = sample_hz;
    const glm::dvec3 origin = capture.tracking.front().hmd.position;
    clip->samples.reserve(capture.tracking.size());
    for (const mocap::TrackedTick& tick : capture.tracking) {
      proto::PoseMessage pose;
      pose.valid_mask = 0b111;
      // Controllers report their grips; the captured wrists sit kGripToWristM ahead of them.
      const mocap::DevicePose devices[3] = {
          tick.hmd, mocap::controller_from_wrist(tick.left, kGripToWristM),
          mocap::controller_from_wrist(tick.right, kGripToWristM)};
      for (std::size_t d = 0; d < proto::kDeviceCount; ++d) {
        const glm::dvec3 p = devices[d].position - glm::dvec3(origin.x, 0.0, origin.z);
        pose.devices[d].position_ws = {static_cast<float>(p.x), static_cast<float>(p.y),
                                       static_cast<float>(p.z)};
        pose.devices[d].orientation_ws = to_proto(devices[d].rotation);
      }
      clip->samples.push_back(pose);
    }
    clips.push_back(std::move(clip));
  }
  return clips;
}

MocapTrack::MocapTrack(std::shared_ptr<const MocapClip> clip, const TrackOptions& options)
    : clip_(std::move(clip)), options_(options) {
  if (!clip_ || clip_->samples.size() < 2)
    throw std::invalid_argument("empty mocap clip");
  if (!(options_.speed > 0.0))
    options_.speed = 1.0;
}

bool MocapTrack::active(double t_s) const {
  return options_.loop || options_.start_offset_s + t_s * options_.speed <= clip_->duration_s();
}

proto::PoseMessage MocapTrack::sample(double t_s) const {
  const double duration = clip_->duration_s();
  double clip_t = options_.start_offset_s + std::max(0.0, t_s) * options_.speed;
  if (options_.loop) {
    const double period = 2.0 * duration;
    clip_t = std::fmod(clip_t, period);
    if (clip_t > duration)
      clip_t = period - clip_t;  // backward half of the ping-pong
  }
  clip_t = std::clamp(clip_t, 0.0, duration);
  const double index_f = clip_t * clip_->sample_hz;
  const std::size_t last = clip_->samples.size() - 1;
  const std::size_t i0 = std::min(static_cast<std::size_t>(index_f), last);
  const std::size_t i1 = std::min(i0 + 1, last);
  const float a = static_cast<float>(index_f - static_cast<double>(i0));
  const proto::PoseMessage& s0 = clip_->samples[i0];
  const proto::PoseMessage& s1 = clip_->samples[i1];
  proto::PoseMessage pose;
  pose.valid_mask = s0.valid_mask;
  for (std::size_t d = 0; d < proto::kDeviceCount; ++d) {
    const proto::Vec3& p0 = s0.devices[d].position_ws;
    const proto::Vec3& p1 = s1.devices[d].position_ws;
    pose.devices[d].position_ws = {p0.x + (p1.x - p0.x) * a + options_.offset_ws.x,
                                   p0.y + (p1.y - p0.y) * a + options_.offset_ws.y,
                                   p0.z + (p1.z - p0.z) * a + options_.offset_ws.z};
    pose.devices[d].orientation_ws = from_glm(glm::normalize(
        glm::slerp(to_glm(s0.devices[d].orientation_ws), to_glm(s1.devices[d].orientation_ws), a)));
  }
  return pose;
}

proto::Vec3 grid_offset(std::size_t index, std::size_t count, double spacing_m) {
  const std::size_t cols =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(std::sqrt(count))));
  const double half = static_cast<double>(cols - 1) / 2.0;
  const double x = (static_cast<double>(index % cols) - half) * spacing_m;
  const double z = (static_cast<double>(index / cols) - half) * spacing_m;
  return proto::Vec3{static_cast<float>(x), 0.f, static_cast<float>(z)};
}

}  // namespace embody::replay
