// Trunk: the second stage of BodySolver::step. The head sits on the HMD, the neck below it, and the
// pelvis hangs the trunk's rest length under the neck, leaned back by the crouch-and-bend and the
// hunch from the hands, and follows that target on a spring-damper (the paper's configurable
// joints, §2).
//
//   Trunk trunk;
//   trunk.reset(hips_ws);                                        // at calibration
//   const TrunkPose pose = trunk.place(params, body, dt_s, frame, hips_rot, first_tick);
//   trunk.follow(params, dt_s, pose.hips_target_ws, first_tick);  // or set_hips(...)
#pragma once

#include <span>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "embody/core/skeleton.h"
#include "embody/core/solver_params.h"
#include "embody/core/tracking_filter.h"

namespace embody::core {

// The calibrated body the trunk reads.
struct TrunkBody {
  std::span<const glm::vec3, kJointCount> rest_offsets_ls;  // parent space, metres
  glm::vec3 eye_offset_head_ls{0.f};  // the eyes from the head joint, head frame, metres
  float standing_eye_height_m = 0.f;  // the eyes above the ground at calibration
  float ground_y_m = 0.f;             // the floor's height, world space
};

// Where the trunk's joints go this tick (world space).
struct TrunkPose {
  glm::quat hips_rot{1.f, 0.f, 0.f, 0.f};  // the pelvis' rotation: its heading about +Y
  glm::vec3 head_ws{0.f};
  glm::quat head_rot{1.f, 0.f, 0.f, 0.f};  // the HMD's orientation turned to the avatar's +Z
  glm::vec3 neck_ws{0.f};
  glm::quat neck_rot{1.f, 0.f, 0.f, 0.f};  // half-way between the pelvis' heading and the head
  float trunk_m = 0.f;                     // rest length, hips to neck, metres
  glm::vec3 hips_target_ws{0.f};           // where the spring pulls the pelvis
};

// At most this share of the trunk's length may the pelvis sit behind or beside the neck: the trunk
// stays at least 45° from horizontal (a deep crouch may raise it, crouch_max_lean_share).
inline constexpr float kTrunkMaxLeanShare = 0.7f;
// A crouch never shortens the trunk's vertical extent below this share of its length.
inline constexpr float kTrunkMinVerticalShare = 0.3f;

class Trunk {
 public:
  void reset(const glm::vec3& hips_ws);
  // Head, neck and the pelvis' target under them. Updates the hunch filter.
  TrunkPose place(const SolverParams& params, const TrunkBody& body, float dt_s,
                  const TrackedFrame& frame, const glm::quat& hips_rot, bool first_tick);
  // The pelvis follows `hips_target_ws` on the spring-damper; on the first tick it starts there.
  void follow(const SolverParams& params, float dt_s, const glm::vec3& hips_target_ws,
              bool first_tick);
  // The pelvis placed by another stage (the match gait), at rest; `hips_target_ws` is this tick's
  // target, which the velocity feed-forward differentiates next tick.
  void set_hips(const glm::vec3& hips_ws, const glm::vec3& hips_target_ws);

  const glm::vec3& hips_ws() const { return hips_ws_; }
  float hunch_m() const { return hunch_m_; }

 private:
  glm::vec3 hips_ws_{0.f};
  glm::vec3 hips_velocity_ws_{0.f};
  glm::vec3 prev_hips_target_ws_{0.f};  // [embody] for the velocity feed-forward
  float hunch_m_ = 0.f;                 // [embody] low-passed pelvis set-back from the hands
};

}  // namespace embody::core
