// The tracking filter stage: held poses, wrists, HMD speed and heading (the paper's §2.4.1, §3.3).
#include "embody/core/tracking_filter.h"

#include <cmath>

#include <glm/geometric.hpp>

namespace embody::core {
namespace {

glm::vec3 wrist_behind(const Pose& grip, float grip_to_wrist_m) {
  return grip.position_ws + grip.orientation_ws * glm::vec3(0.f, 0.f, grip_to_wrist_m);
}

}  // namespace

glm::vec3 hmd_heading_ws(const glm::quat& hmd_orientation_ws, const glm::vec3& fallback) {
  // forward - up * forward.y stays horizontal-ish however the head is pitched.
  const glm::vec3 forward = hmd_orientation_ws * glm::vec3(0.f, 0.f, -1.f);
  const glm::vec3 up = hmd_orientation_ws * glm::vec3(0.f, 1.f, 0.f);
  glm::vec3 heading = forward - up * forward.y;
  heading.y = 0.f;
  return glm::dot(heading, heading) > 1e-8f ? heading / glm::length(heading) : fallback;
}

void TrackingFilter::reset(const TrackingInput& standing, float grip_to_wrist_m) {
  frame_ = TrackedFrame{};
  frame_.hmd = standing.hmd;
  frame_.left = standing.left_controller;
  frame_.right = standing.right_controller;
  frame_.wrist_ws = {wrist_behind(frame_.left, grip_to_wrist_m),
                     wrist_behind(frame_.right, grip_to_wrist_m)};
  frame_.valid_mask = standing.valid_mask;
  frame_.body_heading_ws = hmd_heading_ws(standing.hmd.orientation_ws, glm::vec3(0.f, 0.f, -1.f));
  prev_hmd_position_ws_ = standing.hmd.position_ws;
}

const TrackedFrame& TrackingFilter::update(const SolverParams& params, float dt_s,
                                           const TrackingInput& input) {
  TrackedFrame& f = frame_;
  const std::uint8_t mask = input.valid_mask;
  f.lost = (f.valid_mask & ~mask) != 0;
  f.valid_mask = mask;
  if (mask & kHmdValid) {
    f.hmd = input.hmd;
  }
  if (mask & kLeftValid) {
    f.left = input.left_controller;
  }
  if (mask & kRightValid) {
    f.right = input.right_controller;
  }
  f.wrist_ws = {wrist_behind(f.left, params.grip_to_wrist_m),
                wrist_behind(f.right, params.grip_to_wrist_m)};

  // §2.4.1: HMD speed = |current - previous| / dt, optionally horizontal and low-passed (§3.3).
  glm::vec3 hmd_delta = f.hmd.position_ws - prev_hmd_position_ws_;
  if (params.hmd_speed_horizontal) {
    hmd_delta.y = 0.f;
  }
  prev_hmd_position_ws_ = f.hmd.position_ws;
  const bool hmd_tracked = (mask & kHmdValid) != 0;
  const float raw_speed = hmd_tracked ? glm::length(hmd_delta) / dt_s : 0.f;
  const glm::vec3 raw_velocity =
      hmd_tracked ? glm::vec3(hmd_delta.x, 0.f, hmd_delta.z) / dt_s : glm::vec3(0.f);
  const float blend = dt_s / (params.hmd_speed_filter_tau_s + dt_s);
  f.hmd_velocity_ws += (raw_velocity - f.hmd_velocity_ws) * blend;
  if (params.hmd_speed_filter_tau_s > 0.f) {
    f.hmd_speed_mps += (raw_speed - f.hmd_speed_mps) * blend;
  } else {
    f.hmd_speed_mps = raw_speed;
  }
  f.body_heading_ws = hmd_heading_ws(f.hmd.orientation_ws, f.body_heading_ws);
  return f;
}

}  // namespace embody::core
