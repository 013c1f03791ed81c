// A scripted input session shared by the benchmarks: 20 s at 60 Hz of walking a circle, turning,
// crouching and reaching, with a controller dropping out now and then. Built once, then replayed.
#pragma once

#include <cmath>
#include <vector>

#include <embody/core/body_solver.h>

namespace embody::bench {

inline constexpr float kDt = 1.f / 60.f;

inline std::vector<core::TrackingInput> scripted_session(int ticks = 1200) {
  std::vector<core::TrackingInput> session(static_cast<std::size_t>(ticks));
  for (int i = 0; i < ticks; ++i) {
    const float t = float(i) * kDt;
    const float angle = 0.4f * t;
    const float yaw = -angle + 0.4f * std::sin(0.9f * t);
    const glm::quat heading = glm::angleAxis(yaw, glm::vec3(0.f, 1.f, 0.f));
    core::TrackingInput& in = session[std::size_t(i)];
    in.time_s = double(t);
    in.hmd.position_ws = {1.5f * std::sin(angle), 1.63f - 0.1f * (1.f + std::sin(0.5f * t)),
                          1.5f * std::cos(angle) - 1.5f};
    in.hmd.orientation_ws = heading;
    const float swing = 0.2f * std::sin(3.f * t);
    in.left_controller.position_ws = in.hmd.position_ws + heading * glm::vec3(-0.25f, -0.7f, swing);
    in.right_controller.position_ws =
        in.hmd.position_ws + heading * glm::vec3(0.25f, -0.6f + 0.3f * std::sin(t), -0.3f);
    in.left_controller.orientation_ws = heading;
    in.right_controller.orientation_ws = heading;
    in.valid_mask = (i % 600) > 590 ? core::kHmdValid | core::kRightValid : core::kAllValid;
  }
  return session;
}

}  // namespace embody::bench
