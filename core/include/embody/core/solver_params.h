// Every threshold and factor of the body solver, in one struct.
//
// SolverParams::seed() is the paper (Fly 2021, shared/seed/paper.txt) read as FIELD.md §1 says;
// SolverParams::embody() is our improved preset: the seed plus switches (marked [embody]) that the
// paper does not have. A switch whose value is 0 / false behaves exactly like the paper.
// docs/solver.md has the same table with the reasons.
#pragma once

#include <cstdint>
#include <string_view>

namespace embody::core {

enum class CalibrationMode : std::uint8_t {
  // Default: the avatar is scaled to the user's stature, measured from the standing eye height.
  scale_to_user = 0,
  // The paper's §3.2: the avatar keeps BodyProfile::height_m and the ground is moved so the
  // avatar's
  // eyes sit at the measured eye height (ground_offset_m = eye height - avatar eye height).
  fixed_avatar_ground_offset = 1,
};

struct SolverParams {
  // --- Calibration ------------------------------------------------------------------------------
  CalibrationMode calibration_mode = CalibrationMode::scale_to_user;
  // Eye height / stature: 0.936 (Drillis & Contini 1966 via Winter 2009 Fig. 4.1). Not in the
  // paper.
  float eye_height_ratio = 0.936f;

  // Wrist behind the controller's grip point along the controller's +Z, metres (not in the paper;
  // typical for OpenXR grip poses).
  float grip_to_wrist_m = 0.07f;

  // --- Balance: Algorithm 1 (Evaluate Balance) ---------------------------------------------------
  // θ = angle(COP->COM, up); a step is considered only when θ > this. Alg. 1 line 3: 10°.
  float theta_trigger_rad = 0.17453293f;

  // --- Balance: Algorithm 2 (Check Distance)
  // ------------------------------------------------------ "Feet near COP": a step happens only if
  // a foot is within this distance of COP; both feet this far or farther trigger Reset Foot. Alg. 2
  // lines 1 and 12: 0.5 m.
  float check_distance_cop_m = 0.5f;
  // F_D steps when |F_S -> Q| <= this and F_S is planted; otherwise F_S steps. Alg. 2 line 2: 0.3
  // m.
  float check_distance_q_m = 0.3f;

  // --- Step: Algorithm 4 (Follow Foot Path) and §2.4
  // ---------------------------------------------- t += dt * (step_length_factor * |P0P2| +
  // hmd_speed_factor * |HMD speed|), §2.4.1: 10 and 10 (1/m, s/m).
  float step_length_factor = 10.f;
  float hmd_speed_factor = 10.f;
  // §2.4 rule 2: a step completes within 1 s. The speed modifier is raised to at least
  // 1 / max_step_duration_s and the step is forced to land when this time has elapsed.
  float max_step_duration_s = 1.f;
  // §2.4: P1 is the midpoint raised to "the height of the magnitude of a step": P1.y = ground +
  // step_height_factor * |P0P2| (the foot's apex is half of that). Seed 1.0.
  float step_height_factor = 1.f;
  // [embody] Upper bound of P1's height above the ground, metres; 0 = unbounded (paper).
  float max_step_height_m = 0.f;

  // --- Reset: Algorithm 5 (Reset Foot) and §2.4.2
  // ------------------------------------------------- Control over a foot is disabled for this
  // long, during which it falls back to neutral. 0.5 s.
  float reset_duration_s = 0.5f;
  // §2.4.2: a tracking loss (any valid bit going from set to clear) resets both feet.
  bool reset_on_tracking_loss = true;

  // --- HMD speed (§2.4.1, §3.3)
  // -------------------------------------------------------------------- [embody] Time constant of
  // a first-order low-pass on the HMD speed, seconds; 0 = raw per-frame speed |p_now - p_prev| / dt
  // (paper). The paper's §3.3 suggests a low-pass filter.
  float hmd_speed_filter_tau_s = 0.f;
  // [embody] Use only the horizontal HMD speed (false: 3-D speed, as the paper).
  bool hmd_speed_horizontal = false;

  // --- Trunk: spring-damper joints standing in for the paper's configurable joints (§2)
  // ----------- The hips follow their target with x'' = k (target - x) - c x', integrated
  // implicitly (stable at any dt). Stiffness 1/s², damping 1/s. Seed: ω = 40 rad/s, critically
  // damped (c = 2ω).
  float trunk_stiffness = 1600.f;
  float trunk_damping = 80.f;
  // The hips never lag their target by more than this, metres (keeps the trunk length sane).
  float trunk_max_lag_m = 0.15f;

  // --- [embody] switches
  // ---------------------------------------------------------------------------- Lean / hip hinge:
  // the hips stay back over the feet while the head moves up to this far horizontally from the
  // feet's midpoint, so leaning bends the trunk instead of stepping. 0 = off (paper: the trunk
  // hangs straight below the head; all users noticed it cannot lean, §3.4.1).
  float hip_hinge_max_m = 0.f;
  // Crouch: when the head is lower than standing, the hips move back by this fraction of the drop
  // (VRIK's moveBodyBackWhenCrouching). 0 = off.
  float crouch_hips_back_factor = 0.f;
  // Max stance width: when the feet are farther apart than this, the foot far from Q steps (the
  // paper's §3.4.1 revision against "doing a split"). 0 = off.
  float max_stance_width_m = 0.f;
  // Extrapolated COM: Q is predicted this many seconds ahead with the COM's velocity
  // (velocity-aware balance, Hof's XCoM idea). 0 = off.
  float com_velocity_lookahead_s = 0.f;
  // Turn in place: when the HMD's heading differs from the feet's mean heading by more than this,
  // the foot that trails steps to re-align (the paper has no turning rule). 0 = off.
  float turn_in_place_rad = 0.f;
  // Foot yaw following the body: a stepping foot turns to the body's heading while it moves (paper:
  // a foot's rotation is only reset by Algorithm 5).
  bool foot_yaw_follows_body = false;
  // Hysteresis: after a step lands, no new step starts for this long, seconds. 0 = off.
  float step_cooldown_s = 0.f;
  // The step target is pulled back to within this horizontal distance from the hips, metres, so the
  // leg can reach it. 0 = off.
  float max_step_length_m = 0.f;

  // The paper's values (FIELD.md §1 readings).
  static SolverParams seed() { return SolverParams{}; }
  // Our preset: the seed with the [embody] switches on (a later tuning pass fits them to mocap).
  static SolverParams embody();
};

enum class ParamsError : std::uint8_t {
  ok = 0,
  non_finite,          // a field is NaN or Inf
  negative,            // a length, time, factor or switch is negative
  bad_eye_ratio,       // eye_height_ratio outside (0.8, 1.0)
  bad_step_duration,   // max_step_duration_s <= 0 or reset_duration_s < 0
  bad_check_distance,  // check distances <= 0
  bad_calibration_mode,
};
std::string_view to_string(ParamsError error);
ParamsError validate(const SolverParams& params);

}  // namespace embody::core
