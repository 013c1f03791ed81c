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
#include "embody/core/match_gait.h"
#include "embody/core/motion_database.h"
#include "embody/core/skeleton.h"
#include "embody/core/solver_params.h"
#include "embody/core/tracking_filter.h"
#include "embody/core/tracking_input.h"
#include "embody/core/trunk.h"

namespace embody::core {

// docs/conventions.md foot states: 0 planted, 1 stepping, 2 resetting.
enum class FootState : std::uint8_t { planted = 0, stepping = 1, resetting = 2 };

enum class StepEventKind : std::uint8_t {
  step_started = 0,   // the foot left the ground towards target_ws (Algorithm 4 begins)
  step_landed = 1,    // the foot reached target_ws and is planted
  reset_started = 2,  // Algorithm 5 began: control disabled for reset_duration_s
  reset_ended = 3,    // Algorithm 5 ended: the foot is planted at its neutral position
};
std::string_view to_string(StepEventKind kind);

struct StepEvent {
  Foot foot = Foot::left;
  StepEventKind kind = StepEventKind::step_started;
  glm::vec3 position_ws{0.f};  // the foot's ground point when the event happened
  glm::vec3 target_ws{0.f};    // the step's target (= position_ws for landings and reset ends)
};

inline constexpr int kMaxStepEvents = 8;

struct JointTransform {
  glm::vec3 position{0.f};                 // metres
  glm::quat rotation{1.f, 0.f, 0.f, 0.f};  // unit
};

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

// Bits of SolveOutput::ik_unreachable_mask: that limb's target was out of reach this tick.
inline constexpr std::uint8_t kIkLeftArm = 1u << 0;
inline constexpr std::uint8_t kIkRightArm = 1u << 1;
inline constexpr std::uint8_t kIkLeftLeg = 1u << 2;
inline constexpr std::uint8_t kIkRightLeg = 1u << 3;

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
  std::uint8_t ik_unreachable_mask = 0;  // kIkLeftArm | ... for targets out of reach this tick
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
  FootState foot_state(Foot foot) const { return feet_[int(foot)].state; }

 private:
  struct FootRuntime {
    FootState state = FootState::planted;
    glm::vec3 position_ws{0.f};  // ground point under the ankle
    glm::vec3 start_ws{0.f};     // P0 of the step, or start of the reset
    glm::vec3 apex_ws{0.f};      // P1 of the step
    glm::vec3 target_ws{0.f};    // P2 of the step, or neutral position of the reset
    // Headings: unit horizontal vectors, the direction the foot's +Z (toes) points in world space.
    glm::vec3 heading_ws{0.f, 0.f, 1.f};
    glm::vec3 start_heading_ws{0.f, 0.f, 1.f};
    glm::vec3 target_heading_ws{0.f, 0.f, 1.f};
    float t = 0.f;          // Bézier parameter, or reset progress
    float elapsed_s = 0.f;  // time since the step or reset began
    float speed_modifier = 1.f;
  };

  // [embody] A running peak-and-trough detector with hysteresis (the hands' swing): an extreme is
  // confirmed once the signal has come back `hysteresis` from it, so its own time is known (its age
  // then). Then it looks for the opposite extreme.
  struct ExtremeDetector {
    struct Confirmed {
      bool found = false;
      float value = 0.f;  // the extreme's value
      float age_s = 0.f;  // how long ago it was
      bool maximum = false;
    };
    float value = 0.f;  // the running extreme
    float age_s = 0.f;  // time since it
    bool seeking_max = true;
    Confirmed update(float sample, float dt_s, float hysteresis);
  };

  void solve_pose(const TrackingInput& input, SolveOutput& out);
  // [match] The feet from the match gait's output (positions, headings, states, events).
  void take_match_feet(SolveOutput& out);
  void advance_feet(float dt_s, SolveOutput& out);
  void evaluate_balance(SolveOutput& out);
  void evaluate_gait(SolveOutput& out);
  // [embody] The gait phase locked to the hand swing: `handled` (a lift-off started, or a foot is
  // still in the air), `waiting` (locked, no lift-off due: the distance trigger is only a widened
  // backstop) or `unlocked` (the distance trigger decides as without the lock).
  enum class GaitLock : std::uint8_t { unlocked, waiting, handled };
  GaitLock phase_locked_gait(SolveOutput& out);
  bool lock_is_on() const;
  bool phase_lock_enabled() const;  // the hand-swing gait phase is on
  void follow_step_period(float interval_s);
  void track_hand_swing(float dt_s, const glm::vec3& left_wrist_ws,
                        const glm::vec3& right_wrist_ws);
  void hand_swing_event();
  void retarget_step(int foot, float land_in_s);
  glm::vec3 gait_landing_target(int foot, float landing_in_s) const;
  // The hip joint of a leg (0 left, 1 right) on a pelvis at `hips_ws` turned by `hips_rot`.
  glm::vec3 hip_joint_ws(int side, const glm::vec3& hips_ws, const glm::quat& hips_rot) const;
  float ankle_above_sole_m(int side) const;  // the ankle joint's height above the sole
  void start_step(Foot foot, const glm::vec3& target_ws, SolveOutput& out);
  void start_reset(Foot foot, SolveOutput& out);
  glm::vec3 neutral_foot_ws(Foot foot) const;
  void compute_com(SolveOutput& out) const;
  static void push_event(SolveOutput& out, Foot foot, StepEventKind kind, const glm::vec3& pos,
                         const glm::vec3& target);

  SolverParams params_{};
  BodyProfile profile_{};
  std::array<glm::vec3, kJointCount> rest_offsets_ls_{};
  std::array<float, kSegmentTypeCount> segment_mass_kg_{};
  std::array<float, kSegmentTypeCount> segment_com_fraction_{};
  float total_mass_kg_ = 0.f;
  float stature_m_ = 0.f;
  float ground_y_m_ = 0.f;
  float standing_eye_height_m_ = 0.f;  // above the ground
  float upper_arm_m_ = 0.f, forearm_m_ = 0.f, thigh_m_ = 0.f, shank_m_ = 0.f;
  glm::vec3 eye_offset_head_ls_{0.f};  // eyes relative to the head joint, head frame
  float head_length_m_ = 0.f;          // head joint to vertex
  float hand_m_ = 0.f;                 // wrist to 3rd metacarpale
  float foot_m_ = 0.f;                 // heel to toe tip

  // Stage 1: the tracking filter (held poses, wrists, HMD speed, the body's heading).
  TrackingFilter tracking_{};
  // The avatar's heading: unit horizontal vector, where its +Z (forward) points in world space.
  const glm::vec3& body_heading_ws() const { return tracking_.frame().body_heading_ws; }
  // [embody] Low-passed horizontal HMD velocity (m/s), for the gait.
  const glm::vec3& hmd_velocity_ws() const { return tracking_.frame().hmd_velocity_ws; }
  // [embody] The pelvis' heading (= the body's unless hips_yaw_feet_weight > 0).
  glm::vec3 hips_heading_ws_{0.f, 0.f, -1.f};
  // [embody] The low-passed heading of the turn-in-place check.
  glm::vec3 turn_heading_ws_{0.f, 0.f, -1.f};
  std::array<glm::vec3, 2> elbow_pole_ws_{};  // [embody] low-passed elbow poles (unit), by side
  float stance_half_width_m_ = 0.f;           // a foot's neutral spot beside the pelvis
  std::uint8_t last_stepped_ = 1;             // the foot that stepped last (gait alternation)
  // [embody] head bob tracking (gait phase).
  float bob_prev_y_ = 0.f;
  float bob_velocity_ = 0.f;      // low-passed vertical HMD velocity, m/s
  float bob_peak_y_ = 0.f;        // highest HMD height since the last minimum
  float bob_since_min_s_ = 10.f;  // time since the last gait minimum
  float bob_period_s_ = 0.55f;    // last time between gait minima
  float bob_pending_s_ = -1.f;    // >= 0: a bob-timed step starts when this reaches 0
  // [embody] the gait phase locked to the hand swing.
  float lock_period_s_ = 0.55f;   // estimated step period, seconds
  float lock_next_lift_s_ = 0.f;  // time until the scheduled lift-off (when lock_scheduled_)
  bool lock_scheduled_ = false;
  std::uint8_t lock_next_foot_ = 0;      // the foot of the next scheduled lift-off
  std::uint8_t lock_regular_peaks_ = 0;  // beats in a row whose interval matched the one before
  float lock_since_event_s_ = 10.f;      // time since the gait event the lock last used
  // [embody] hand-swing gait phase (gait_hand_swing_min_m).
  float hand_centre_m_ = 0.f;              // low-passed fore-aft hand separation
  ExtremeDetector hand_swing_{};           // extremes of the separation about its centre
  float hand_previous_m_ = 0.f;            // the last confirmed extreme before it
  float hand_since_extreme_s_ = 10.f;      // time since the last confirmed extreme (the true one)
  float hand_event_interval_s_ = 0.f;      // > 0 on the tick a counted extreme is confirmed
  float hand_previous_interval_s_ = 10.f;  // the interval of the counted extreme before
  std::uint8_t hand_event_foot_ = 0;       // the foot that lands after it

  // Stage 2: the trunk (head, neck, the pelvis' lean and spring-damper).
  Trunk trunk_{};

  std::array<FootRuntime, 2> feet_{};
  float cooldown_s_ = 0.f;

  // [match] The match gait (GaitMode::match) and its database.
  const MotionDatabase* motion_db_ = nullptr;
  MatchGait match_{};
  MatchGaitOutput match_out_{};
  bool match_imbalanced_ = false;  // the previous tick's balance test, the gait's guard
  bool calibrated_ = false;
  bool first_step_ = true;
};

}  // namespace embody::core
