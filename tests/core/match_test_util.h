// A small synthetic motion database for the match gait's tests: a user of eye height 1.63 m
// standing, walking forward, walking backwards and turning in place, with feet planted on a
// regular gait. Built the way tools/eval builds one from captures (features from
// MatchFeatureHistory, poses in the HMD's heading space, in eye heights).
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include <embody/core/match_features.h>
#include <embody/core/motion_database.h>

#include "core_test_util.h"

namespace embody::core::test {

// One tick of a synthetic capture, world space, floor at y = 0.
struct SyntheticTick {
  glm::vec3 hmd_ws{0.f};
  float yaw_rad = 0.f;  // 0 faces -Z, positive turns left
  std::array<glm::vec3, 2> ankle_ws{};
  std::array<bool, 2> contact{};
};

inline glm::quat yaw_quat(float yaw_rad) {
  return glm::angleAxis(yaw_rad, glm::vec3(0.f, 1.f, 0.f));
}

// Adds one clip (ticks at 60 Hz) to the builder.
inline void add_synthetic_clip(const std::vector<SyntheticTick>& ticks,
                               MotionDatabaseBuilder& builder, float speed_of_clip = 0.f,
                               int group = -1) {
  constexpr float kH = kEyeHeightM;
  std::vector<float> features(ticks.size() * kMatchFeatureCount);
  std::vector<MatchPose> poses(ticks.size());
  MatchFeatureHistory history;
  for (std::size_t t = 0; t < ticks.size(); ++t) {
    const SyntheticTick& k = ticks[t];
    const glm::quat q = yaw_quat(k.yaw_rad);
    const glm::vec3 heading = hmd_heading(q, glm::vec3(0.f, 0.f, -1.f));
    const glm::vec3 left_wrist = k.hmd_ws + q * glm::vec3(-0.22f, -0.78f, 0.05f);
    const glm::vec3 right_wrist = k.hmd_ws + q * glm::vec3(0.22f, -0.78f, 0.05f);
    if (t == 0) {
      history.reset(k.hmd_ws, heading, left_wrist, right_wrist);
    } else {
      history.push(1.f / 60.f, k.hmd_ws, heading, left_wrist, right_wrist);
    }
    history.features(kH, 0.f, k.ankle_ws, &features[t * kMatchFeatureCount]);
    const glm::vec3 right{-heading.z, 0.f, heading.x};
    const auto to_hs = [&](const glm::vec3& v) {
      return glm::vec3(glm::dot(v, right), v.y, glm::dot(v, heading)) / kH;
    };
    MatchPose& pose = poses[t];
    // The pelvis drops as the walk speeds up (so clips differ in more than the feet).
    const glm::vec3 pelvis =
        k.hmd_ws + glm::vec3(0.f, -0.72f - 0.05f * std::fabs(speed_of_clip), 0.f) + heading * 0.05f;
    pose.pelvis_hs = to_hs(pelvis - k.hmd_ws);
    pose.pelvis_forward_hs = {0.f, 0.f, 1.f};
    for (std::size_t s = 0; s < 2; ++s) {
      glm::vec3 ankle = to_hs(k.ankle_ws[s] - k.hmd_ws);
      ankle.y = k.ankle_ws[s].y / kH;
      pose.ankle_hs[s] = ankle;
      pose.knee_hs[s] = {ankle.x, 0.29f, ankle.z + 0.03f};
      pose.toe_hs[s] = {ankle.x, 0.01f, ankle.z + 0.09f};
      pose.contact[s] = k.contact[s] ? 1.f : 0.f;
    }
  }
  builder.add_clip(features, poses, group);
}

// Walking along the heading at `speed_mps` (negative: backwards) for `seconds`, turning at
// `yaw_rate` rad/s; steps of 0.5 s, each foot in the air for 40 % of its cycle.
inline std::vector<SyntheticTick> synthetic_walk(float speed_mps, float yaw_rate, float seconds) {
  std::vector<SyntheticTick> ticks;
  const int n = int(seconds * 60.f);
  glm::vec3 position{0.f, kEyeHeightM, 0.f};
  float yaw = 0.f;
  std::array<glm::vec3, 2> planted{glm::vec3(-0.1f, 0.08f, 0.f), glm::vec3(0.1f, 0.08f, 0.f)};
  for (int i = 0; i < n; ++i) {
    const float t = float(i) / 60.f;
    const glm::vec3 heading = yaw_quat(yaw) * glm::vec3(0.f, 0.f, -1.f);
    const glm::vec3 right{-heading.z, 0.f, heading.x};
    SyntheticTick k;
    k.hmd_ws = position +
               glm::vec3(0.f, 0.02f * std::sin(t * 4.f * 3.14159265f), 0.f) * std::fabs(speed_mps);
    k.yaw_rad = yaw;
    for (int s = 0; s < 2; ++s) {
      // Each foot's cycle is 1 s: in the air from its phase 0 to 0.4, on the ground after.
      const float phase = std::fmod(t + (s == 0 ? 0.f : 0.5f), 1.f);
      const bool moving = speed_mps != 0.f || yaw_rate != 0.f;
      const glm::vec3 spot = glm::vec3(position.x, 0.08f, position.z) +
                             right * (s == 0 ? -0.1f : 0.1f) + heading * (0.35f * speed_mps);
      if (moving && phase < 0.4f) {
        const float u = phase / 0.4f;
        k.ankle_ws[std::size_t(s)] = glm::mix(planted[std::size_t(s)], spot, u) +
                                     glm::vec3(0.f, 0.08f * std::sin(u * 3.14159265f), 0.f);
        k.contact[std::size_t(s)] = false;
        if (phase + 1.f / 60.f >= 0.4f) {
          planted[std::size_t(s)] = spot;
        }
      } else {
        k.ankle_ws[std::size_t(s)] = planted[std::size_t(s)];
        k.contact[std::size_t(s)] = true;
      }
    }
    ticks.push_back(k);
    position += heading * (speed_mps / 60.f);
    yaw += yaw_rate / 60.f;
  }
  return ticks;
}

// Standing (2 s), walking forward at 1.2 m/s (4 s), backwards at 0.6 m/s (3 s), turning in place
// at 1 rad/s (3 s).
inline MotionDatabaseStorage synthetic_database() {
  MotionDatabaseBuilder builder;
  add_synthetic_clip(synthetic_walk(0.f, 0.f, 2.f), builder);
  add_synthetic_clip(synthetic_walk(1.2f, 0.f, 4.f), builder, 1.2f);
  add_synthetic_clip(synthetic_walk(-0.6f, 0.f, 3.f), builder, -0.6f);
  add_synthetic_clip(synthetic_walk(0.f, 1.f, 3.f), builder);
  return builder.build(MatchFeatureWeights{}, 60.f);
}

// The first frame of each clip above.
// Two subjects who stood and walked forward (at slightly different speeds), nothing else: walking
// backwards or turning in place is a motion neither did.
inline MotionDatabaseStorage two_subject_database() {
  MotionDatabaseBuilder builder;
  for (const int subject : {1, 2}) {
    const float speed = 1.1f + 0.2f * float(subject);
    add_synthetic_clip(synthetic_walk(0.f, 0.f, 2.f), builder, 0.f, subject);
    add_synthetic_clip(synthetic_walk(speed, 0.f, 4.f), builder, speed, subject);
  }
  return builder.build({}, 60.f);
}

inline constexpr int kStandingClipStart = 0;
inline constexpr int kWalkClipStart = 120;
inline constexpr int kBackwardsClipStart = 360;
inline constexpr int kTurnClipStart = 540;

}  // namespace embody::core::test
