// BodySolver: the per-avatar body solver (the paper's method, docs/solver.md).
//
// One BodySolver per avatar. calibrate() once from the profile and a standing pose, then step()
// once per tick with the caller's fixed dt. step() never allocates, never throws and touches no
// global state; its output goes into a caller-owned SolveOutput. Same inputs -> bit-identical
// outputs.
//
//   embody::core::BodySolver solver;
//   solver.calibrate(profile, embody::core::SolverParams::embody(), standing_input);
//   embody::core::SolveOutput out;
//   for (;;) { if (solver.step(1.f / 60.f, input, out) != InputError::ok) { /* reject */ } }
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "embody/core/balance.h"
#include "embody/core/body_profile.h"
#include "embody/core/gait.h"
#include "embody/core/limbs.h"
#include "embody/core/match_gait.h"
#include "embody/core/motion_database.h"
#include "embody/core/skeleton.h"
#include "embody/core/solver_params.h"
#include "embody/core/tracking_filter.h"
#include "embody/core/tracking_input.h"
#include "embody/core/trunk.h"

namespace embody::core {

struct FootOutput {
  FootState state = FootState::planted;
  float progress = 0.f;        // stepping: Bézier t in [0, 1]; resetting: elapsed / duration
  glm::vec3 position_ws{0.f};  // ground point under the ankle (y = ground when planted)
  glm::vec3 target_ws{0.f};    // where the foot is going (= position_ws when planted)
  // Where the toes point on the ground: a unit horizontal vector (the rest foot's toes point +Z;
  // the foot's yaw about +Y is atan2(heading_ws.x, heading_ws.z), left to the caller: the tick
  // spends no trigonometry on an output most callers never read).
  glm::vec3 heading_ws{0.f, 0.f, 1.f};
};

// Everything one tick produces. Caller-owned; fixed size (no heap); about 1.6 KB.
struct SolveOutput {
  // Every joint, indexed by index_of(Joint): world space (position m, rotation) ...
  std::array<JointTransform, kJointCount> world;
  // ... and local space (relative to the parent joint; the hips' local = its world transform).
  // Rotations are relative to the VRM T-pose rest (identity local rotation = rest).
  std::array<JointTransform, kJointCount> local;

  glm::vec3 com_ws{0.f};  // centre of mass (§2.1)
  glm::vec3 cop_ws{0.f};  // centre of pressure: the feet's midpoint on the ground (§2.2)
  glm::vec3 q_ws{0.f};    // COM projected on the ground (§2.3)
  float theta_rad = 0.f;  // angle(COP->COM, up), Algorithm 1 line 1
  float phi_rad = 0.f;    // signed angle ImF -> ImD, CCW from above, (-π, π]; + = imbalance left
  bool imbalanced = false;    // theta_rad > SolverParams::theta_trigger_rad
  float hmd_speed_mps = 0.f;  // the speed used by the step speed modifier
  float ground_y_m = 0.f;     // floor height used for the feet (non-zero in fixed-avatar mode)

  std::array<FootOutput, 2> feet;  // indexed by Foot

  std::array<StepEvent, kMaxStepEvents> events;  // this tick's events, [0, event_count)
  std::uint8_t event_count = 0;
  std::uint8_t ik_unreachable_mask = 0;  // kIkLeftArm | ... (limbs.h) out of reach this tick
};

enum class CalibrationError : std::uint8_t {
  ok = 0,
  bad_profile,          // validate(BodyProfile) failed: see ProfileError
  bad_params,           // validate(SolverParams) failed: see ParamsError
  bad_input,            // validate(TrackingInput) failed
  hmd_not_tracked,      // the standing input has no valid HMD pose
  height_out_of_range,  // the stature implied by the eye height is outside 1.0..2.5 m
  bad_proportions,      // validate(HumanoidProportions) failed (the overload that takes them)
  // params.gait_mode is match but no valid database was set: call set_motion_database first.
  no_motion_database,
};
std::string_view to_string(CalibrationError error);

class BodySolver {
 public:
  // Calibrates from the profile (sex, mass; height in fixed-avatar mode) and a standing input: the
  // HMD's height above y = 0 is the eye height. Places the feet under the body, planted. May be
  // called again at any time (it resets the solver). On error the solver is left unchanged.
  CalibrationError calibrate(const BodyProfile& profile, const SolverParams& params,
                             const TrackingInput& standing);
  // The same with the avatar's own proportions (fractions of stature; e.g. measured from the
  // avatar model the user wears, or from a capture's skeleton) instead of the default humanoid's
  // (SolverParams::joint_centre_proportions picks which default). params.leg_slack_ratio still
  // applies. Stature still comes from the eye height: stature = eye height /
  // params.eye_height_ratio, so `proportions.eye_height` should equal params.eye_height_ratio.
  CalibrationError calibrate(const BodyProfile& profile, const SolverParams& params,
                             const TrackingInput& standing, const HumanoidProportions& proportions);

  // One tick of `dt_s` seconds (the caller's fixed dt, 1/120 to 1/30 s typical; accepted (0,
  // 0.25]). Validates `input` first; on error returns it and leaves both the solver and `out`
  // untouched.
  InputError step(float dt_s, const TrackingInput& input, SolveOutput& out);

  // The database of the match gait (GaitMode::match): shared, read-only, owned by the caller, who
  // keeps it alive and unchanged while this solver runs. Set it before calibrate(); calibrate()
  // keeps it. nullptr detaches it.
  void set_motion_database(const MotionDatabase* database) { motion_db_ = database; }
  const MotionDatabase* motion_database() const { return motion_db_; }
  // When in its search interval this avatar's match gait searches, in [0, 1) of the interval
  // (default 0); set before calibrate(). Many avatars calibrated on one tick search on one tick
  // unless a server spreads them (embody-server gives each avatar id its share).
  void set_match_search_phase(float phase) { match_search_phase_ = phase; }
  // The match gait's state (which frame plays, how often it searched), for tools and tests.
  const MatchGait& match_gait() const { return match_; }

  bool calibrated() const { return calibrated_; }
  float stature_m() const { return stature_m_; }
  float ground_y_m() const { return ground_y_m_; }
  const BodyProfile& profile() const { return profile_; }
  const SolverParams& params() const { return params_; }
  // The avatar's rest offsets (parent space, metres), valid after calibrate().
  std::span<const glm::vec3, kJointCount> rest_offsets_ls() const { return rest_offsets_ls_; }
  // Where the HMD sits: the eyes relative to the head joint in the head's frame (+Y up, +Z
  // forward), metres; valid after calibrate(). Clients put the headset here on the avatar.
  const glm::vec3& eye_offset_head_ls() const { return eye_offset_head_ls_; }
  FootState foot_state(Foot foot) const { return gait_.foot(foot).state; }
  // The rule gait (the feet, their steps and timing), for tools and tests.
  const Gait& gait() const { return gait_; }

 private:
  // [match] The match gait moves the feet this tick (GaitMode::match with a database attached;
  // detaching the database after calibration falls back to the rules).
  bool matching() const;
  LimbsBody limbs_body() const;  // the calibrated limbs, as the limbs stage reads them
  void write_outputs(const BalanceState& balance, SolveOutput& out) const;
  void compute_com(SolveOutput& out) const;

  SolverParams params_{};
  BodyProfile profile_{};
  std::array<glm::vec3, kJointCount> rest_offsets_ls_{};
  std::array<float, kSegmentTypeCount> segment_mass_kg_{};
  std::array<float, kSegmentTypeCount> segment_com_fraction_{};
  float total_mass_kg_ = 0.f;
  float stature_m_ = 0.f;
  float ground_y_m_ = 0.f;
  float standing_eye_height_m_ = 0.f;  // above the ground
  glm::vec3 eye_offset_head_ls_{0.f};  // eyes relative to the head joint, head frame
  float head_length_m_ = 0.f;          // head joint to vertex
  float hand_m_ = 0.f;                 // wrist to 3rd metacarpale
  float foot_m_ = 0.f;                 // heel to toe tip
  GaitBody gait_body_{};               // the legs as the gait reads them
  float upper_arm_m_ = 0.f, forearm_m_ = 0.f, thigh_m_ = 0.f, shank_m_ = 0.f;

  // Stage 1: the tracking filter (held poses, wrists, HMD speed, the body's heading).
  TrackingFilter tracking_{};
  // Stage 2: the trunk (head, neck, the pelvis' lean and spring-damper).
  Trunk trunk_{};
  // [embody] The pelvis' heading this tick (= the body's unless hips_yaw_feet_weight > 0; the
  // captured pelvis' under the match gait).
  glm::vec3 hips_heading_ws_{0.f, 0.f, -1.f};
  // Stage 3: the gait, the rules (Gait: the feet, Algorithms 1-5, the predictive gait) or the
  // match gait (MatchGait, drawing the lower body from a database of captured motion).
  Gait gait_{};
  const MotionDatabase* motion_db_ = nullptr;
  float match_search_phase_ = 0.f;
  MatchGait match_{};
  MatchGaitOutput match_out_{};
  bool match_imbalanced_ = false;  // the previous tick's balance test, the match gait's guard
  // Stage 4: the limbs (the spine, arm and leg IK into the pose).
  Limbs limbs_{};

  bool calibrated_ = false;
  bool first_step_ = true;
};

}  // namespace embody::core
