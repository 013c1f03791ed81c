#include "embody/core/solver_params.h"

#include <cmath>

#include "embody/core/motion_database.h"

namespace embody::core {

SolverParams SolverParams::embody() {
  SolverParams p = seed();
  // The gait, turn, stance, posture and step-size values are fitted to the bundled motion capture
  // (data/mocap) by tools/eval/tune.py, which scores each candidate with embody-eval at 30, 60 and
  // 90 Hz so that no value hangs on one tick rate (docs/solver.md, "Tuning the preset"). They are
  // the search's, unrounded: near its optimum the gait is chaotic (a small change can move a
  // clip's steps by half a stride). docs/solver.md, "The embody preset", describes each switch.
  // The avatar takes the user's stature: a fixed-size avatar over a moved ground puts the feet of a
  // user who is not the profile's height off the floor they stand on (docs/solver.md).
  p.calibration_mode = CalibrationMode::scale_to_user;
  p.max_step_height_m = 0.05f;          // apex 2.5 cm: the seed's 0.5 * |step| is a high knee lift
  p.hmd_speed_filter_tau_s = 0.1446f;   // §3.3: low-pass instead of raw frame differences
  p.hmd_speed_horizontal = true;        // nodding is not walking
  p.trunk_velocity_feedforward = 1.0f;  // the pelvis keeps up with a walking head
  p.trunk_feedforward_vertical_share = 0.f;  // ... but the spring smooths its bounces
  p.elbow_from_controller = 0.8f;            // elbows bend where the grips put the forearms
  p.elbow_pole_tau_s = 0.1f;
  p.crouch_pelvis_share = 0.7748f;
  p.crouch_dead_zone_m = 0.0608f;
  p.crouch_pelvis_max_drop_share = 0.5742f;  // knees fold so far; reaching down is a hinge
  p.crouch_max_lean_share = 0.98f;           // the trunk may bend nearly flat to reach the floor
  p.hunch_from_hands_gain = 1.9909f;
  p.max_stance_width_m = 0.3875f;  // §3.4.1: "doing a split"
  p.turn_in_place_rad = 0.6038f;   // 35°
  p.foot_yaw_follows_body = true;
  p.turn_heading_tau_s = 2.0572f;
  p.step_cooldown_s = 0.0217f;
  p.max_step_length_m = 0.7823f;
  p.joint_centre_proportions = true;
  p.leg_ik_softness_m = 0.0642f;  // soft leg IK: no knee pop at full extension
  p.gait_step_duration_s = 0.5567f;
  p.gait_trigger_m = 0.3294f;
  p.gait_predict_s = 0.006f;
  p.gait_lead_s = 0.2685f;
  p.hips_yaw_feet_weight = 0.4497f;
  p.step_easing = true;
  p.stance_width_m = 0.2351f;  // VRIK's footDistance is 0.3 m
  p.gait_bob_min_m = 0.004f;
  p.gait_bob_trigger_factor = 5.0f;
  p.gait_bob_step_share = 0.757f;
  p.gait_bob_delay_s = 0.154f;
  p.gait_trailing_foot_on_bob = true;  // no limp with a long landing lead
  // Hand-swing gait phase: the hands' counter-swing re-times the steps and names the landing
  // foot; the phase lock's shares and gates below are the ones it runs with.
  p.gait_hand_swing_min_m = 0.1081f;
  p.gait_hand_lag_s = 0.0364f;
  p.gait_hand_hysteresis_m = 0.0644f;
  p.gait_hand_centre_tau_s = 1.6727f;
  p.gait_unreachable_step_m = 0.0398f;  // a foot the leg cannot reach steps
  p.gait_swing_share = 0.7594f;
  p.gait_stance_lead_share = 0.4171f;
  p.gait_lock_timeout_periods = 1.1543f;
  p.gait_lock_min_speed_mps = 0.7f;
  p.gait_lock_tolerance = 0.0917f;
  p.settle_on_first_tick = true;  // a user calibrated leaning starts with the feet under the pelvis
  p.leg_slack_ratio = 0.0055f;    // the search's; 1 cm of slack, knees a touch bent when standing
  return p;
}

SolverParams SolverParams::match() {
  SolverParams p = embody();
  p.gait_mode = GaitMode::match;
  return p;
}

std::string_view to_string(ParamsError error) {
  switch (error) {
    case ParamsError::ok:
      return "ok";
    case ParamsError::non_finite:
      return "non_finite";
    case ParamsError::negative:
      return "negative";
    case ParamsError::bad_eye_ratio:
      return "bad_eye_ratio";
    case ParamsError::bad_step_duration:
      return "bad_step_duration";
    case ParamsError::bad_check_distance:
      return "bad_check_distance";
    case ParamsError::bad_calibration_mode:
      return "bad_calibration_mode";
    case ParamsError::bad_gait_mode:
      return "bad_gait_mode";
    case ParamsError::out_of_range:
      return "out_of_range";
  }
  return "unknown";
}

namespace {

// Every float field once; validate() checks each, embody-eval --params sets them by name.
#define EMBODY_FLOAT_FIELD(name) \
  SolverParamFloat {             \
#name, &SolverParams::name   \
  }
constexpr SolverParamFloat kFloatFields[] = {
    // One field per line, so that a new field is a one-line change.
    // clang-format off
    EMBODY_FLOAT_FIELD(eye_height_ratio),
    EMBODY_FLOAT_FIELD(grip_to_wrist_m),
    EMBODY_FLOAT_FIELD(theta_trigger_rad),
    EMBODY_FLOAT_FIELD(check_distance_cop_m),
    EMBODY_FLOAT_FIELD(check_distance_q_m),
    EMBODY_FLOAT_FIELD(step_length_factor),
    EMBODY_FLOAT_FIELD(hmd_speed_factor),
    EMBODY_FLOAT_FIELD(max_step_duration_s),
    EMBODY_FLOAT_FIELD(step_height_factor),
    EMBODY_FLOAT_FIELD(max_step_height_m),
    EMBODY_FLOAT_FIELD(reset_duration_s),
    EMBODY_FLOAT_FIELD(hmd_speed_filter_tau_s),
    EMBODY_FLOAT_FIELD(trunk_stiffness),
    EMBODY_FLOAT_FIELD(trunk_damping),
    EMBODY_FLOAT_FIELD(trunk_max_lag_m),
    EMBODY_FLOAT_FIELD(trunk_velocity_feedforward),
    EMBODY_FLOAT_FIELD(trunk_feedforward_vertical_share),
    EMBODY_FLOAT_FIELD(max_stance_width_m),
    EMBODY_FLOAT_FIELD(turn_in_place_rad),
    EMBODY_FLOAT_FIELD(turn_heading_tau_s),
    EMBODY_FLOAT_FIELD(step_cooldown_s),
    EMBODY_FLOAT_FIELD(max_step_length_m),
    EMBODY_FLOAT_FIELD(crouch_pelvis_share),
    EMBODY_FLOAT_FIELD(crouch_dead_zone_m),
    EMBODY_FLOAT_FIELD(crouch_pelvis_max_drop_share),
    EMBODY_FLOAT_FIELD(crouch_max_lean_share),
    EMBODY_FLOAT_FIELD(elbow_from_controller),
    EMBODY_FLOAT_FIELD(elbow_pole_tau_s),
    EMBODY_FLOAT_FIELD(match_search_interval_s),
    EMBODY_FLOAT_FIELD(match_candidates),
    EMBODY_FLOAT_FIELD(match_min_play_s),
    EMBODY_FLOAT_FIELD(match_blend_halflife_s),
    EMBODY_FLOAT_FIELD(match_foot_halflife_s),
    EMBODY_FLOAT_FIELD(match_unlock_m),
    EMBODY_FLOAT_FIELD(match_guard_swing_s),
    EMBODY_FLOAT_FIELD(match_pelvis_share),
    EMBODY_FLOAT_FIELD(match_release_share),
    EMBODY_FLOAT_FIELD(hunch_from_hands_gain),
    EMBODY_FLOAT_FIELD(hunch_filter_tau_s),
    EMBODY_FLOAT_FIELD(gait_step_duration_s),
    EMBODY_FLOAT_FIELD(gait_trigger_m),
    EMBODY_FLOAT_FIELD(gait_predict_s),
    EMBODY_FLOAT_FIELD(gait_lead_s),
    EMBODY_FLOAT_FIELD(gait_bob_min_m),
    EMBODY_FLOAT_FIELD(gait_bob_step_share),
    EMBODY_FLOAT_FIELD(gait_bob_delay_s),
    EMBODY_FLOAT_FIELD(gait_bob_trigger_factor),
    EMBODY_FLOAT_FIELD(stance_width_m),
    EMBODY_FLOAT_FIELD(hips_yaw_feet_weight),
    EMBODY_FLOAT_FIELD(leg_slack_ratio),
    EMBODY_FLOAT_FIELD(leg_ik_softness_m),
    EMBODY_FLOAT_FIELD(gait_swing_share),
    EMBODY_FLOAT_FIELD(gait_stance_lead_share),
    EMBODY_FLOAT_FIELD(gait_lock_timeout_periods),
    EMBODY_FLOAT_FIELD(gait_lock_min_speed_mps),
    EMBODY_FLOAT_FIELD(gait_lock_tolerance),
    EMBODY_FLOAT_FIELD(gait_hand_swing_min_m),
    EMBODY_FLOAT_FIELD(gait_hand_lag_s),
    EMBODY_FLOAT_FIELD(gait_hand_hysteresis_m),
    EMBODY_FLOAT_FIELD(gait_hand_centre_tau_s),
    EMBODY_FLOAT_FIELD(gait_unreachable_step_m),
    // clang-format on
};
#undef EMBODY_FLOAT_FIELD
#define EMBODY_BOOL_FIELD(name) \
  SolverParamBool {             \
#name, &SolverParams::name  \
  }
constexpr SolverParamBool kBoolFields[] = {
    EMBODY_BOOL_FIELD(reset_on_tracking_loss),   EMBODY_BOOL_FIELD(hmd_speed_horizontal),
    EMBODY_BOOL_FIELD(foot_yaw_follows_body),    EMBODY_BOOL_FIELD(gait_trailing_foot_on_bob),
    EMBODY_BOOL_FIELD(joint_centre_proportions), EMBODY_BOOL_FIELD(step_easing),
    EMBODY_BOOL_FIELD(settle_on_first_tick),
};
#undef EMBODY_BOOL_FIELD

}  // namespace

std::span<const SolverParamFloat> solver_param_floats() {
  return kFloatFields;
}

std::span<const SolverParamBool> solver_param_bools() {
  return kBoolFields;
}

ParamsError validate(const SolverParams& p) {
  for (const SolverParamFloat& f : kFloatFields) {
    if (!std::isfinite(p.*f.field)) {
      return ParamsError::non_finite;
    }
  }
  for (const SolverParamFloat& f : kFloatFields) {
    if (p.*f.field < 0.f) {
      return ParamsError::negative;
    }
  }
  if (p.calibration_mode != CalibrationMode::scale_to_user &&
      p.calibration_mode != CalibrationMode::fixed_avatar_ground_offset) {
    return ParamsError::bad_calibration_mode;
  }
  if (p.gait_mode != GaitMode::rules && p.gait_mode != GaitMode::match) {
    return ParamsError::bad_gait_mode;
  }
  if (p.eye_height_ratio <= 0.8f || p.eye_height_ratio >= 1.f) {
    return ParamsError::bad_eye_ratio;
  }
  if (p.max_step_duration_s <= 0.f) {
    return ParamsError::bad_step_duration;
  }
  if (p.check_distance_cop_m <= 0.f || p.check_distance_q_m <= 0.f) {
    return ParamsError::bad_check_distance;
  }
  if (p.gait_swing_share <= 0.f || p.gait_swing_share > 1.f || p.gait_stance_lead_share > 2.f ||
      p.leg_slack_ratio > 0.1f || p.trunk_velocity_feedforward > 1.f ||
      p.crouch_max_lean_share >= 1.f || p.elbow_from_controller > 1.f ||
      p.trunk_feedforward_vertical_share > 1.f || p.match_candidates < 1.f ||
      p.match_candidates > float(kMatchMaxCandidates) || p.match_pelvis_share > 1.f ||
      p.match_release_share < 0.5f || p.match_release_share > 1.f) {
    return ParamsError::out_of_range;
  }
  return ParamsError::ok;
}

}  // namespace embody::core
