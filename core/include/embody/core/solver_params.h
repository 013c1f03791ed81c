// Every threshold and factor of the body solver, in one struct.
//
// SolverParams::seed() is the method of M. Fly, "Simulating avatar self-embodiment using 3-points
// of tracking" (Aalborg University, 2021) with the paper's values (Algorithms 1-5, §2.4);
// docs/solver.md, "Readings of the paper", says how its ambiguities are resolved.
// SolverParams::embody() is our preset: the seed plus switches (marked [embody]) that the paper
// does not have. A switch whose value is 0 / false behaves exactly like the paper.
// docs/solver.md has the same table with the reasons.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace embody::core {

enum class CalibrationMode : std::uint8_t {
  // [embody] The avatar is scaled to the user's stature, measured from the standing eye height
  // (embody(), match()).
  scale_to_user = 0,
  // The paper's §3.2 (seed()): the avatar keeps BodyProfile::height_m and the ground is moved so
  // the avatar's eyes sit at the measured eye height (ground_offset_m = eye height - avatar eye
  // height).
  fixed_avatar_ground_offset = 1,
};

// Which gait moves the lower body (docs/motion-matching.md).
enum class GaitMode : std::uint8_t {
  // The rules: the paper's Algorithms 1-5, with the [embody] gait switches when they are set.
  rules = 0,
  // Motion matching: the lower body drawn from a database of captured frames (match_gait.h). Needs
  // BodySolver::set_motion_database before calibrate.
  match = 1,
};

struct SolverParams {
  // --- Calibration ------------------------------------------------------------------------------
  CalibrationMode calibration_mode = CalibrationMode::fixed_avatar_ground_offset;
  // Eye height / stature: 0.936 (Drillis & Contini 1966 via Winter 2009 Fig. 4.1). Not in the
  // paper.
  float eye_height_ratio = 0.936f;

  // Wrist behind the controller's grip point along the controller's +Z, metres (not in the paper;
  // typical for OpenXR grip poses).
  float grip_to_wrist_m = 0.07f;

  // --- Balance: Algorithm 1 (Evaluate Balance) ---------------------------------------------------
  // θ = angle(COP->COM, up); a step is considered only when θ > this. Alg. 1 line 3: 10°.
  float theta_trigger_rad = 0.17453293f;

  // --- Balance: Algorithm 2 (Check Distance) -----------------------------------------------------
  // "Feet near COP": a step happens only if a foot is within this distance of COP; both feet this
  // far or farther trigger Reset Foot. Alg. 2 lines 1 and 12: 0.5 m.
  float check_distance_cop_m = 0.5f;
  // F_D steps when |F_S -> Q| <= this and F_S is planted; otherwise F_S steps. Alg. 2 line 2: 0.3
  // m.
  float check_distance_q_m = 0.3f;

  // --- Step: Algorithm 4 (Follow Foot Path) and §2.4 ---------------------------------------------
  // t += dt * (step_length_factor * |P0P2| + hmd_speed_factor * |HMD speed|), §2.4.1: 10 and 10
  // (1/m, s/m).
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

  // --- Reset: Algorithm 5 (Reset Foot) and §2.4.2 ------------------------------------------------
  // Control over a foot is disabled for this long, during which it falls back to neutral. 0.5 s.
  float reset_duration_s = 0.5f;
  // §2.4.2: a tracking loss (any valid bit going from set to clear) resets both feet.
  bool reset_on_tracking_loss = true;

  // --- HMD speed (§2.4.1, §3.3) ------------------------------------------------------------------
  // [embody] Time constant of a first-order low-pass on the HMD speed, seconds; 0 = raw per-frame
  // speed |p_now - p_prev| / dt (paper). The paper's §3.3 suggests a low-pass filter.
  float hmd_speed_filter_tau_s = 0.f;
  // [embody] Use only the horizontal HMD speed (false: 3-D speed, as the paper).
  bool hmd_speed_horizontal = false;

  // --- Trunk: a spring-damper for the paper's configurable joints (§2) ---------------------------
  // The hips follow their target with x'' = k (target - x) - c x', integrated implicitly (stable at
  // any dt). Stiffness 1/s², damping 1/s. Seed: ω = 40 rad/s, critically damped (c = 2ω).
  float trunk_stiffness = 1600.f;
  float trunk_damping = 80.f;
  // [embody] Share of the target's own velocity the damping lets through: the damper acts on
  // x' - share * target' instead of x', so a pelvis following a head that walks at constant
  // speed does not trail it by 2 v / ω (6 cm at 1.2 m/s with the seed's spring). 0 = off.
  float trunk_velocity_feedforward = 0.f;
  // [embody] ... on the vertical this share of it (1: all of it; 0: the spring smooths the
  // pelvis' ups and downs, a hop's or a nod's, while it still keeps up with a walking head).
  // In [0, 1].
  float trunk_feedforward_vertical_share = 1.f;
  // The hips never lag their target by more than this, metres (keeps the trunk length sane).
  float trunk_max_lag_m = 0.15f;

  // --- [embody] switches -------------------------------------------------------------------------
  // Max stance width: when the feet are farther apart than this, the foot far from Q steps (the
  // paper's §3.4.1 revision against "doing a split"). 0 = off.
  float max_stance_width_m = 0.f;
  // Turn in place: when the HMD's heading differs from the feet's mean heading by more than this,
  // the foot that trails steps to re-align (the paper has no turning rule). 0 = off.
  float turn_in_place_rad = 0.f;
  // [embody] The turn-in-place check (gait mode) uses the HMD heading low-passed with this time
  // constant, seconds: looking round for a moment does not turn the feet. 0 = the raw heading.
  float turn_heading_tau_s = 0.f;
  // Foot yaw following the body: a stepping foot turns to the body's heading while it moves (paper:
  // a foot's rotation is only reset by Algorithm 5).
  bool foot_yaw_follows_body = false;
  // Hysteresis: after a step lands, no new step starts for this long, seconds. 0 = off.
  float step_cooldown_s = 0.f;
  // The step target is pulled back to within this horizontal distance from the hips, metres, so the
  // leg can reach it. 0 = off.
  float max_step_length_m = 0.f;

  // --- [embody] gait, posture and body model (docs/solver.md, "The embody preset") ---------------
  // Joint-centre proportions: the head joint at the skull base (0.910 H), the neck joint at C7
  // (0.865 H) and the shoulder joints at the glenohumeral centres (0.215 H apart) instead of the
  // chin, acromion height and biacromial breadth of the seed's table (docs/solver.md).
  bool joint_centre_proportions = false;
  // Crouch and bend: when the head drops below standing by more than crouch_dead_zone_m, the
  // pelvis follows the head down by the dead zone plus this share of the rest (the knees bend)
  // and the trunk flexes at the hips for the remainder, which moves the pelvis back behind the
  // head (the hip hinge of bending over). 0 = off (the trunk hangs straight below the neck).
  float crouch_pelvis_share = 0.f;
  // Only the part of the head's drop beyond this counts for the crouch and bend, metres.
  float crouch_dead_zone_m = 0.f;
  // [embody] Knees fold only so far: the pelvis' share of a deep bend saturates softly (x d / (d +
  // x), x = share * drop, d = this fraction of the pelvis' standing height) and the trunk flexes
  // for the rest, so reaching to the floor is a hinge over bent knees, not a pelvis on the floor.
  // 0 = no limit (the share holds at any depth).
  float crouch_pelvis_max_drop_share = 0.f;
  // [embody] Every lean of the trunk (hinge, hunch, crouch) is held to 0.7 of its length, at least
  // 45° from horizontal; the crouch's own lean may go up to this share (a deep bend to the floor
  // is a trunk nearly flat over half-bent knees, not a pelvis on the floor). In [0, 1); below
  // 0.7 (and 0, the default) it changes nothing.
  float crouch_max_lean_share = 0.f;
  // Hunch from the hands: hanging arms hang from the shoulders, so hands that sit farther behind
  // the eyes (along the heading) than a standing body's eyes are ahead of its shoulders tell
  // that the trunk leans forward; the pelvis is moved back behind the neck by this gain times
  // that excess (low-passed over hunch_filter_tau_s). Only hands below the shoulders count.
  // 0 = off.
  float hunch_from_hands_gain = 0.f;
  float hunch_filter_tau_s = 0.3f;
  // Predictive gait: when > 0 the paper's Algorithms 1-3 no longer trigger steps. A planted foot
  // steps when it is farther than gait_trigger_m from where it should be gait_predict_s from
  // now (its spot beside the pelvis, moved on with the filtered HMD velocity); it lands where
  // that spot will be gait_lead_s after the step ends, and the step takes this long (s).
  float gait_step_duration_s = 0.f;
  float gait_trigger_m = 0.f;
  float gait_predict_s = 0.f;
  float gait_lead_s = 0.f;
  // Gait phase from the head bob: a walking head is lowest when a foot is about to lift off, so
  // a minimum of the HMD height (after a fall of at least gait_bob_min_m, while the HMD moves
  // faster than 0.25 m/s) starts the trailing foot's step, timed to end by the next minimum
  // (gait_bob_step_share of the last bob period). Between minima the distance trigger needs
  // gait_bob_trigger_factor x gait_trigger_m. 0 = off.
  float gait_bob_min_m = 0.f;
  float gait_bob_step_share = 0.85f;
  float gait_bob_delay_s = 0.1f;  // the minimum is a heel strike; the other foot lifts this later
  float gait_bob_trigger_factor = 2.f;
  // [embody] A bob-timed step is the trailing foot's (the one furthest behind along the direction
  // of travel), not the one furthest from its spot: with a long landing lead the foot that has
  // just landed ahead is the furthest, and stepping it again is a limp. false = furthest foot.
  bool gait_trailing_foot_on_bob = false;
  // Lateral distance between the feet's neutral spots, metres; 0 = the hip joints' width.
  float stance_width_m = 0.f;
  // The pelvis' heading is this mix of the feet's mean heading and the HMD's (0 = the HMD's,
  // the paper: the trunk turns with the head).
  float hips_yaw_feet_weight = 0.f;
  // Ease each step in and out (smoothstep on the Bézier parameter): no jerk at lift-off and
  // landing.
  bool step_easing = false;
  // [embody] Thigh + shank are this much longer (fraction of stature) than the hip joints'
  // height above the ankle joints of a straight-legged rest pose, so the pelvis at its standing
  // height leaves the knees slightly bent and a planted foot stays within reach for longer.
  // Optical-capture skeletons measure about 6 % of the leg more than the straight-leg height
  // (docs/solver.md). 0 = straight legs (paper).
  float leg_slack_ratio = 0.f;
  // [embody] Soft leg IK (soft_reach_m): within this distance of full extension the legs keep a
  // little knee bend instead of snapping straight, metres. 0 = off (hard IK, the paper).
  float leg_ik_softness_m = 0.f;

  // --- [embody] Gait phase shared by the hand swing (below) -------------------------------------
  // Each counted extreme of the hand swing re-times an oscillator of period = the time between
  // extremes: the landing foot is made to land then, and the other foot lifts so that its own
  // swing ends one period later. A stepping foot lands ahead of where the pelvis will be by the
  // filtered HMD velocity x gait_stance_lead_share x period (half the distance the body covers
  // while that foot is planted). Without extremes for gait_lock_timeout_periods periods, or below
  // gait_lock_min_speed_mps, the distance trigger of the predictive gait takes over again.
  float gait_swing_share = 0.79f;        // swing duration / step period (walking: ~0.8)
  float gait_stance_lead_share = 0.62f;  // landing lead, periods of travel
  float gait_lock_timeout_periods = 1.9f;
  float gait_lock_min_speed_mps = 0.38f;
  // The lock holds only after two extremes in a row came within this share of the interval of
  // the one before (a regular gait); 0 = no check.
  float gait_lock_tolerance = 0.f;

  // --- [embody] Hand-swing gait phase (docs/solver.md, "Hand-swing gait phase") ------------------
  // Walking arms swing against the legs: the left hand is furthest forward about when the right
  // foot lands. With gait_hand_swing_min_m > 0 (and gait_step_duration_s > 0), each extreme of
  // the hands' fore-aft separation (left wrist minus right wrist along the heading, about its
  // centre low-passed over gait_hand_centre_tau_s) that lies at least gait_hand_swing_min_m from
  // the extreme before it re-times the phase-locked gait, and says which foot lands: the one
  // opposite the forward hand, gait_hand_lag_s after the extreme. Its period is the time between
  // extremes. Both controllers must be tracked.
  // 0 = off.
  float gait_hand_swing_min_m = 0.f;
  float gait_hand_lag_s = 0.09f;
  float gait_hand_hysteresis_m = 0.03f;  // an extreme counts once the separation is this past it
  float gait_hand_centre_tau_s = 1.f;
  // [embody] While walking (filtered HMD speed >= gait_lock_min_speed_mps), a planted foot whose
  // ankle is more than this beyond the leg's reach steps (the distance trigger fires for it),
  // metres: it would otherwise hang in the air behind the body. 0 = off.
  float gait_unreachable_step_m = 0.f;
  // [embody] The first tick after calibration starts the body settled: the hunch filter at its
  // target and the planted feet under the pelvis where that tick puts it (the paper's
  // calibration stands them under the head, so a user leaning at calibration starts with the
  // feet off to one side and keeps them there until a step).
  bool settle_on_first_tick = false;
  // [embody] The elbows bend towards where the controllers' orientation puts them (a forearm back
  // from the wrist along the grip's +Z) by this share, the fixed pole (down, back, out) by the
  // rest. 0 = the fixed pole only. In [0, 1].
  float elbow_from_controller = 0.f;
  float elbow_pole_tau_s = 0.f;  // low-pass of that pole, seconds (0: none)

  // --- Match gait (gait_mode == match; match_gait.h, docs/motion-matching.md) -------------------
  GaitMode gait_mode = GaitMode::rules;
  // Seconds between searches; the matched clip plays on in between (and a search also happens
  // when it ends).
  float match_search_interval_s = 0.1f;
  // How many best-matching frames play at once; the pose is their mean (1..8).
  float match_candidates = 8.f;
  // A frame is a candidate only with at least this much of its clip left to play, seconds.
  float match_min_play_s = 0.2f;
  // Half-life of the inertialization offset after a jump to another frame, seconds (0: pop).
  float match_blend_halflife_s = 0.1f;
  // Half-life of a released foot's offset from the captured foot, seconds (0: snap).
  float match_foot_halflife_s = 0.05f;
  // A planted foot more than this from where the played frame has it (horizontally, metres) is
  // released: the feet follow the match instead of staying behind.
  float match_unlock_m = 0.3f;
  // A foot released by a guard (the drift above or the balance test) stays in the air at least
  // this long before the frame may plant it again, seconds.
  float match_guard_swing_s = 0.2f;
  // The hips stand this share of the way from the trunk's own target (under the neck, leaning
  // and crouching with the head: trunk.h) to the matched frame's pelvis. In [0, 1]; 1 = the
  // matched pelvis alone.
  float match_pelvis_share = 0.5f;
  // A planted foot is released once at least this share of the playing candidates (and more than
  // half) has it off the ground; a released one is planted once half of them have it on. In
  // [0.5, 1]; 1 = all of them.
  float match_release_share = 1.f;

  // The paper's values (docs/solver.md, "Readings of the paper").
  static SolverParams seed() { return SolverParams{}; }
  // Our preset: the seed with the [embody] switches on, their values fitted to the bundled motion
  // capture (docs/solver.md, "Tuning the preset").
  static SolverParams embody();
  // embody() with the match gait: the upper body of embody(), the lower body from captured motion.
  static SolverParams match();
};

enum class ParamsError : std::uint8_t {
  ok = 0,
  non_finite,          // a field is NaN or Inf
  negative,            // a length, time, factor or switch is negative
  bad_eye_ratio,       // eye_height_ratio outside (0.8, 1.0)
  bad_step_duration,   // max_step_duration_s <= 0 or reset_duration_s < 0
  bad_check_distance,  // check distances <= 0
  bad_calibration_mode,
  out_of_range,   // a share or ratio outside its documented range (gait shares, leg slack,
                  // trunk velocity feed-forward and its vertical share, lean share, elbow
                  // guidance)
  bad_gait_mode,  // gait_mode is not a GaitMode enumerator
};
std::string_view to_string(ParamsError error);
ParamsError validate(const SolverParams& params);

// The tunable fields by name (the C++ member name), for tools that read a preset from a file
// (embody-eval --params) and for validate(). Every float field is listed once; the enum
// calibration_mode is not.
struct SolverParamFloat {
  std::string_view name;
  float SolverParams::*field;
};
struct SolverParamBool {
  std::string_view name;
  bool SolverParams::*field;
};
std::span<const SolverParamFloat> solver_param_floats();
std::span<const SolverParamBool> solver_param_bools();

}  // namespace embody::core
