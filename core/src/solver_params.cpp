#include "embody/core/solver_params.h"

#include <cmath>

namespace embody::core {

SolverParams SolverParams::embody() {
  SolverParams p = seed();
  // Fitted against data/mocap with embody-eval (docs/solver.md, "Embody improvements"; the second
  // tuning round searched the gait, turn, stance and posture values jointly, scored at
  // 30, 60 and 90 Hz so that they do not hang on one tick rate).
  p.max_step_height_m = 0.12f;      // apex 6 cm: the seed's 0.5 * |step| is a high knee lift
  p.hmd_speed_filter_tau_s = 0.1f;  // §3.3: low-pass instead of raw frame differences
  p.hmd_speed_horizontal = true;    // nodding is not walking
  p.crouch_pelvis_share = 0.618f;
  p.crouch_dead_zone_m = 0.05f;
  p.hunch_from_hands_gain = 1.128f;
  p.max_stance_width_m = 0.45f;  // §3.4.1: "doing a split"
  p.turn_in_place_rad = 0.735f;  // 42°
  p.foot_yaw_follows_body = true;
  p.turn_heading_tau_s = 2.045f;
  p.step_cooldown_s = 0.079f;
  p.max_step_length_m = 0.614f;
  p.joint_centre_proportions = true;
  p.gait_step_duration_s = 0.289f;
  p.gait_trigger_m = 0.324f;
  p.gait_predict_s = 0.006f;
  p.gait_lead_s = 0.268f;
  p.hips_yaw_feet_weight = 0.064f;
  p.step_easing = true;
  p.stance_width_m = 0.249f;  // VRIK's footDistance is 0.3 m
  p.gait_bob_min_m = 0.004f;
  p.gait_bob_trigger_factor = 3.349f;
  p.gait_bob_step_share = 0.757f;
  p.gait_bob_delay_s = 0.154f;
  // heel_off_max_m and knee_bend_drop_m stay 0: measured, they cost more lower-body error than
  // they saved (docs/solver.md).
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
  }
  return "unknown";
}

ParamsError validate(const SolverParams& p) {
  const float fields[] = {p.eye_height_ratio,
                          p.theta_trigger_rad,
                          p.grip_to_wrist_m,
                          p.check_distance_cop_m,
                          p.check_distance_q_m,
                          p.step_length_factor,
                          p.hmd_speed_factor,
                          p.max_step_duration_s,
                          p.step_height_factor,
                          p.max_step_height_m,
                          p.reset_duration_s,
                          p.hmd_speed_filter_tau_s,
                          p.trunk_stiffness,
                          p.trunk_damping,
                          p.trunk_max_lag_m,
                          p.hip_hinge_max_m,
                          p.crouch_hips_back_factor,
                          p.max_stance_width_m,
                          p.com_velocity_lookahead_s,
                          p.turn_in_place_rad,
                          p.step_cooldown_s,
                          p.max_step_length_m,
                          p.hinge_fade_speed_mps,
                          p.crouch_pelvis_share,
                          p.leg_reach_drop_max_m,
                          p.heel_off_max_m,
                          p.knee_bend_drop_m,
                          p.gait_step_duration_s,
                          p.gait_trigger_m,
                          p.gait_predict_s,
                          p.gait_lead_s,
                          p.stance_width_m,
                          p.hips_yaw_feet_weight,
                          p.crouch_dead_zone_m,
                          p.gait_bob_min_m,
                          p.gait_bob_step_share,
                          p.gait_bob_trigger_factor,
                          p.gait_bob_delay_s,
                          p.hunch_from_hands_gain,
                          p.hunch_filter_tau_s};
  for (const float f : fields) {
    if (!std::isfinite(f)) {
      return ParamsError::non_finite;
    }
  }
  for (const float f : fields) {
    if (f < 0.f) {
      return ParamsError::negative;
    }
  }
  if (p.calibration_mode != CalibrationMode::scale_to_user &&
      p.calibration_mode != CalibrationMode::fixed_avatar_ground_offset) {
    return ParamsError::bad_calibration_mode;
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
  return ParamsError::ok;
}

}  // namespace embody::core
