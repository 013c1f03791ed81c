// TrackingFilter: the first stage of BodySolver::step. It turns one TrackingInput into what the
// later stages read: held poses for devices that lost tracking, the wrists behind the grips, the
// HMD's speed and velocity, and the body's heading.
//
//   TrackingFilter filter;
//   filter.reset(standing);                       // at calibration
//   const TrackedFrame& f = filter.update(params, dt_s, input);  // once per tick
#pragma once

#include <array>
#include <cstdint>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "embody/core/solver_params.h"
#include "embody/core/tracking_input.h"

namespace embody::core {

struct TrackedFrame {
  // The last tracked pose of each device (world space): a device that is not tracked this tick
  // keeps the pose it had when it was last tracked.
  Pose hmd{};
  Pose left{};
  Pose right{};
  // The wrists, SolverParams::grip_to_wrist_m behind the held grips along the grip's +Z, metres.
  std::array<glm::vec3, 2> wrist_ws{};  // indexed by Side
  std::uint8_t valid_mask = kAllValid;  // this tick's TrackingInput::valid_mask
  bool lost = false;                    // a valid bit went from set to clear this tick (§2.4.2)
  // §2.4.1: |p_now - p_prev| / dt of the HMD (m/s); horizontal only with hmd_speed_horizontal;
  // low-passed over hmd_speed_filter_tau_s when that is > 0 (§3.3). 0 while the HMD is lost.
  float hmd_speed_mps = 0.f;
  // The HMD's horizontal velocity low-passed over hmd_speed_filter_tau_s (m/s, y = 0).
  glm::vec3 hmd_velocity_ws{0.f};
  // Where the body faces: the HMD's forward on the ground, a unit horizontal vector. Looking
  // straight up or down, the HMD's up vector gives it; it is never recomputed from an angle, so the
  // tick needs no trigonometry.
  glm::vec3 body_heading_ws{0.f, 0.f, -1.f};
};

// The HMD's forward on the ground (unit), or `fallback` when the HMD's forward and up give none.
glm::vec3 hmd_heading_ws(const glm::quat& hmd_orientation_ws, const glm::vec3& fallback);

class TrackingFilter {
 public:
  // Starts from the standing calibration pose: its poses are held, its HMD position is the
  // previous one for the first tick's speed, the heading is its HMD's.
  void reset(const TrackingInput& standing, float grip_to_wrist_m);
  // One tick of `dt_s` seconds (> 0) with a validated input.
  const TrackedFrame& update(const SolverParams& params, float dt_s, const TrackingInput& input);
  const TrackedFrame& frame() const { return frame_; }

 private:
  TrackedFrame frame_{};
  glm::vec3 prev_hmd_position_ws_{0.f};
};

}  // namespace embody::core
