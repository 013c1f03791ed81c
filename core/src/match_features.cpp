// Motion-matching features from the tracked history (docs/motion-matching.md, "Features").
#include "embody/core/match_features.h"

#include <cmath>

#include <glm/geometric.hpp>

#include "embody/core/balance.h"

namespace embody::core {

glm::vec3 hmd_heading(const glm::quat& hmd_orientation_ws, const glm::vec3& fallback) {
  const glm::vec3 forward = hmd_orientation_ws * glm::vec3(0.f, 0.f, -1.f);
  const glm::vec3 up = hmd_orientation_ws * glm::vec3(0.f, 1.f, 0.f);
  glm::vec3 heading = forward - up * forward.y;
  heading.y = 0.f;
  const float length2 = glm::dot(heading, heading);
  return length2 > 1e-8f ? heading / std::sqrt(length2) : fallback;
}

void MatchFeatureHistory::reset(const glm::vec3& hmd_ws, const glm::vec3& heading_ws,
                                const glm::vec3& left_wrist_ws, const glm::vec3& right_wrist_ws) {
  newest_ = 0;
  count_ = 1;
  ring_[0] = Sample{0.f, hmd_ws, heading_ws, left_wrist_ws, right_wrist_ws};
}

void MatchFeatureHistory::push(float dt_s, const glm::vec3& hmd_ws, const glm::vec3& heading_ws,
                               const glm::vec3& left_wrist_ws, const glm::vec3& right_wrist_ws) {
  newest_ = (newest_ + 1) % kCapacity;
  count_ = count_ < kCapacity ? count_ + 1 : kCapacity;
  ring_[std::size_t(newest_)] = Sample{dt_s, hmd_ws, heading_ws, left_wrist_ws, right_wrist_ws};
}

MatchFeatureHistory::Sample MatchFeatureHistory::at_age(float window_s, float& span_s) const {
  int index = newest_;
  float age = 0.f;
  for (int held = 1; held < count_; ++held) {
    const Sample& later = ring_[std::size_t(index)];
    const int earlier_index = (index + kCapacity - 1) % kCapacity;
    const Sample& earlier = ring_[std::size_t(earlier_index)];
    if (age + later.dt_s >= window_s && later.dt_s > 0.f) {
      // The window's start lies between `earlier` and `later`: interpolate.
      const float t = (window_s - age) / later.dt_s;  // 0 at later, 1 at earlier
      Sample s;
      s.hmd_ws = later.hmd_ws + (earlier.hmd_ws - later.hmd_ws) * t;
      s.left_ws = later.left_ws + (earlier.left_ws - later.left_ws) * t;
      s.right_ws = later.right_ws + (earlier.right_ws - later.right_ws) * t;
      // Headings: turn rates only need the earlier one within a tick's accuracy.
      s.heading_ws = t < 0.5f ? later.heading_ws : earlier.heading_ws;
      span_s = window_s;
      return s;
    }
    age += later.dt_s;
    index = earlier_index;
  }
  span_s = age;
  return ring_[std::size_t(index)];
}

void MatchFeatureHistory::features(float eye_height_m, float ground_y_m,
                                   const std::array<glm::vec3, 2>& ankles_ws, float* out) const {
  const Sample& now = ring_[std::size_t(newest_)];
  const glm::vec3 forward = now.heading_ws;
  const glm::vec3 right{-forward.z, 0.f, forward.x};
  const float inv_h = 1.f / eye_height_m;
  // World vector -> heading space (x right, y up, z forward), in eye heights.
  const auto to_hs = [&](const glm::vec3& v) {
    return glm::vec3(glm::dot(v, right), v.y, glm::dot(v, forward)) * inv_h;
  };
  const auto put = [&](int at, const glm::vec3& v) {
    out[at] = v.x;
    out[at + 1] = v.y;
    out[at + 2] = v.z;
  };
  out[kFeatureHeadHeight] = (now.hmd_ws.y - ground_y_m) * inv_h;
  float short_span = 0.f, long_span = 0.f;
  const Sample short_ago = at_age(kShortWindowS, short_span);
  const Sample long_ago = at_age(kLongWindowS, long_span);
  const float inv_short = short_span > 0.f ? 1.f / short_span : 0.f;
  const float inv_long = long_span > 0.f ? 1.f / long_span : 0.f;
  put(kFeatureHeadVelocity, to_hs(now.hmd_ws - short_ago.hmd_ws) * inv_short);
  put(kFeatureHeadVelocity + 3, to_hs(now.hmd_ws - long_ago.hmd_ws) * inv_long);
  out[kFeatureYawRate] = signed_angle_about_up(short_ago.heading_ws, forward) * inv_short;
  out[kFeatureYawRate + 1] = signed_angle_about_up(long_ago.heading_ws, forward) * inv_long;
  put(kFeatureHands, to_hs(now.left_ws - now.hmd_ws));
  put(kFeatureHands + 3, to_hs(now.right_ws - now.hmd_ws));
  put(kFeatureHandVelocity, to_hs(now.left_ws - short_ago.left_ws) * inv_short);
  put(kFeatureHandVelocity + 3, to_hs(now.right_ws - short_ago.right_ws) * inv_short);
  for (int side = 0; side < 2; ++side) {
    const glm::vec3 foot = to_hs(ankles_ws[std::size_t(side)] - now.hmd_ws);
    out[kFeatureFeet + 2 * side] = foot.x;
    out[kFeatureFeet + 2 * side + 1] = foot.z;
  }
}

}  // namespace embody::core
