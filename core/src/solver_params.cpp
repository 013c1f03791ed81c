#include "embody/core/solver_params.h"

#include <cmath>

namespace embody::core {

SolverParams SolverParams::embody() {
  SolverParams p = seed();
  // Initial guesses; a later pass tunes them against mocap (docs/solver.md, "Presets").
  p.max_step_height_m = 0.12f;      // apex 6 cm: the seed's 0.5 * |step| is a high knee lift
  p.hmd_speed_filter_tau_s = 0.1f;  // §3.3: low-pass instead of raw frame differences
  p.hmd_speed_horizontal = true;    // nodding is not walking
  p.hip_hinge_max_m = 0.15f;        // lean up to 15 cm without stepping (§3.4.1 complaint)
  p.crouch_hips_back_factor = 0.3f;
  p.max_stance_width_m = 0.45f;  // §3.4.1: "doing a split"
  p.com_velocity_lookahead_s = 0.1f;
  p.turn_in_place_rad = 0.7853982f;  // 45°, as RenIK's turn threshold
  p.foot_yaw_follows_body = true;
  p.step_cooldown_s = 0.05f;
  p.max_step_length_m = 0.6f;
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
  const float fields[] = {
      p.eye_height_ratio,         p.theta_trigger_rad,       p.grip_to_wrist_m,
      p.check_distance_cop_m,     p.check_distance_q_m,      p.step_length_factor,
      p.hmd_speed_factor,         p.max_step_duration_s,     p.step_height_factor,
      p.max_step_height_m,        p.reset_duration_s,        p.hmd_speed_filter_tau_s,
      p.trunk_stiffness,          p.trunk_damping,           p.trunk_max_lag_m,
      p.hip_hinge_max_m,          p.crouch_hips_back_factor, p.max_stance_width_m,
      p.com_velocity_lookahead_s, p.turn_in_place_rad,       p.step_cooldown_s,
      p.max_step_length_m};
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
