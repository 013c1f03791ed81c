// The per-avatar solver: the paper's §2 (upper body, lower body, balance, steps) in one tick.
// docs/solver.md maps each step of the method to the functions below.
#include "embody/core/body_solver.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtx/quaternion.hpp>
#include <glm/mat3x3.hpp>

#include "embody/core/two_bone_ik.h"

namespace embody::core {
namespace {

const glm::vec3 kUp{0.f, 1.f, 0.f};

// The rotation by the angle a about +Y, from cos a and sin a (no trigonometry): the half-angle
// quaternion is normalize(1 + cos, sin) or, accurately near a half turn, normalize(sin, 1 - cos),
// which is the same rotation.
glm::quat yaw_rotation(float c, float s) {
  float w, y;
  if (c >= 0.f) {
    w = 1.f + c;
    y = s;
  } else {
    w = s;
    y = 1.f - c;
  }
  const float inv = 1.f / std::sqrt(w * w + y * y);
  return {w * inv, 0.f, y * inv, 0.f};
}

// The rotation about +Y taking +Z to the unit horizontal vector `heading`.
glm::quat heading_rotation(const glm::vec3& heading) {
  return yaw_rotation(heading.z, heading.x);
}

// Normalised lerp between two headings; a half turn (which has no midpoint) turns via the left.
glm::vec3 mix_headings(const glm::vec3& a, const glm::vec3& b, float t) {
  glm::vec3 m = a * (1.f - t) + b * t;
  const float length = std::sqrt(m.x * m.x + m.z * m.z);
  if (length < 1e-4f) {
    return glm::vec3(a.z, 0.f, -a.x) * (t < 0.5f ? 1.f : -1.f);
  }
  return {m.x / length, 0.f, m.z / length};
}

glm::vec3 flat(const glm::vec3& v) {
  return {v.x, 0.f, v.z};
}

glm::vec3 any_perpendicular(const glm::vec3& axis) {
  const glm::vec3 helper = std::fabs(axis.y) < 0.9f ? kUp : glm::vec3(0.f, 0.f, 1.f);
  return glm::normalize(glm::cross(axis, helper));
}

// The rest frames of the bones: the bone's rest axis (towards its child) and a rest "side" (the
// direction its bend sticks out), both axis-aligned in the VRM T-pose.
enum class RestFrame : std::uint8_t {
  trunk,      // axis +Y, side +X
  left_arm,   // axis +X, side -Z (elbow back)
  right_arm,  // axis -X, side -Z
  leg,        // axis -Y, side +Z (knee forward)
};

// The rotation R with R * rest_axis = axis and R * rest_side = side_hint made perpendicular to axis
// (`axis` unit). R = W * Rest^T with W = [axis, side, axis x side]; because the rest frames are
// axis-aligned, the columns of R (images of X, Y, Z) are signed columns of W.
glm::quat rotation_from_axes(RestFrame rest, const glm::vec3& axis, const glm::vec3& side_hint) {
  glm::vec3 side = side_hint - axis * glm::dot(side_hint, axis);
  const float side_length = glm::length(side);
  side = side_length > 1e-6f ? side / side_length : any_perpendicular(axis);
  const glm::vec3 normal = glm::cross(axis, side);
  glm::mat3 m;
  switch (rest) {
    case RestFrame::trunk:  // (r, s, t) = (Y, X, -Z)
      m = glm::mat3(side, axis, -normal);
      break;
    case RestFrame::left_arm:  // (X, -Z, Y)
      m = glm::mat3(axis, normal, -side);
      break;
    case RestFrame::right_arm:  // (-X, -Z, -Y)
      m = glm::mat3(-axis, -normal, -side);
      break;
    case RestFrame::leg:  // (-Y, Z, -X)
      m = glm::mat3(-normal, -axis, side);
      break;
  }
  return glm::normalize(glm::quat_cast(m));
}

glm::vec3 safe_normalize(const glm::vec3& v, const glm::vec3& fallback) {
  const float length = glm::length(v);
  return length > 1e-6f ? v / length : fallback;
}

// Grip frame (-Z along the fingers, +Y up) -> hand frame of the VRM T-pose (left hand's fingers
// along +X, right hand's along -X, palms down). Columns are the images of the hand's X, Y, Z axes.
glm::quat hand_from_grip(Side side) {
  if (side == Side::left) {
    return glm::quat_cast(
        glm::mat3(glm::vec3(0.f, 0.f, -1.f), glm::vec3(-1.f, 0.f, 0.f), glm::vec3(0.f, 1.f, 0.f)));
  }
  return glm::quat_cast(
      glm::mat3(glm::vec3(0.f, 0.f, 1.f), glm::vec3(1.f, 0.f, 0.f), glm::vec3(0.f, 1.f, 0.f)));
}

// Rotation of π about +Y: the HMD looks down -Z, the avatar's head down +Z (docs/conventions.md).
const glm::quat kYawPi{0.f, 0.f, 1.f, 0.f};

float smoothstep01(float x) {
  x = std::clamp(x, 0.f, 1.f);
  return x * x * (3.f - 2.f * x);
}

}  // namespace

std::string_view to_string(StepEventKind kind) {
  switch (kind) {
    case StepEventKind::step_started:
      return "step_started";
    case StepEventKind::step_landed:
      return "step_landed";
    case StepEventKind::reset_started:
      return "reset_started";
    case StepEventKind::reset_ended:
      return "reset_ended";
  }
  return "unknown";
}

std::string_view to_string(CalibrationError error) {
  switch (error) {
    case CalibrationError::ok:
      return "ok";
    case CalibrationError::bad_profile:
      return "bad_profile";
    case CalibrationError::bad_params:
      return "bad_params";
    case CalibrationError::bad_input:
      return "bad_input";
    case CalibrationError::hmd_not_tracked:
      return "hmd_not_tracked";
    case CalibrationError::height_out_of_range:
      return "height_out_of_range";
    case CalibrationError::bad_proportions:
      return "bad_proportions";
    case CalibrationError::no_motion_database:
      return "no_motion_database";
  }
  return "unknown";
}

CalibrationError BodySolver::calibrate(const BodyProfile& profile, const SolverParams& params,
                                       const TrackingInput& standing) {
  return calibrate(profile, params, standing,
                   params.joint_centre_proportions ? joint_centre_proportions(profile.sex)
                                                   : default_proportions(profile.sex));
}

CalibrationError BodySolver::calibrate(const BodyProfile& profile, const SolverParams& params,
                                       const TrackingInput& standing,
                                       const HumanoidProportions& avatar_proportions) {
  if (validate(profile) != ProfileError::ok) {
    return CalibrationError::bad_profile;
  }
  if (validate(params) != ParamsError::ok) {
    return CalibrationError::bad_params;
  }
  if (validate(standing) != InputError::ok) {
    return CalibrationError::bad_input;
  }
  if ((standing.valid_mask & kHmdValid) == 0) {
    return CalibrationError::hmd_not_tracked;
  }
  if (!valid(avatar_proportions) || avatar_proportions.chin_height >= params.eye_height_ratio) {
    return CalibrationError::bad_proportions;
  }
  const float eye_height_ws = standing.hmd.position_ws.y;
  float stature = profile.height_m;
  float ground = 0.f;
  if (params.calibration_mode == CalibrationMode::scale_to_user) {
    stature = eye_height_ws / params.eye_height_ratio;
  } else {
    // The paper's §3.2: keep the avatar, move the ground under it so the eyes line up.
    ground = eye_height_ws - params.eye_height_ratio * stature;
  }
  if (!(stature >= 1.f && stature <= 2.5f)) {
    return CalibrationError::height_out_of_range;
  }
  if (params.gait_mode == GaitMode::match && (motion_db_ == nullptr || !valid(*motion_db_))) {
    return CalibrationError::no_motion_database;
  }

  const MotionDatabase* const motion_db = motion_db_;
  *this = BodySolver{};
  motion_db_ = motion_db;
  params_ = params;
  profile_ = profile;
  profile_.height_m = stature;
  stature_m_ = stature;
  ground_y_m_ = ground;
  standing_eye_height_m_ = eye_height_ws - ground;
  HumanoidProportions proportions = avatar_proportions;
  proportions.leg_slack = params.leg_slack_ratio;
  humanoid_rest_offsets(profile.sex, stature, proportions, rest_offsets_ls_);
  // The eyes (HMD) relative to the head joint, in the head's frame (avatar: +Z forward).
  eye_offset_head_ls_ =
      glm::vec3(0.f, (params.eye_height_ratio - proportions.chin_height) * stature,
                proportions.eye_forward * stature);
  head_length_m_ =
      stature - rest_offsets_ls_[index_of(Joint::head)].y -
      (rest_offsets_ls_[index_of(Joint::neck)].y +
       rest_offsets_ls_[index_of(Joint::upper_chest)].y +
       rest_offsets_ls_[index_of(Joint::chest)].y + rest_offsets_ls_[index_of(Joint::spine)].y +
       rest_offsets_ls_[index_of(Joint::hips)].y);
  hand_m_ = 0.5f * proportions.hand_length * stature;  // wrist to 3rd metacarpale ~ half the hand
  foot_m_ = proportions.foot_length * stature;

  const auto& table = segment_parameters(profile.sex);
  total_mass_kg_ = 0.f;
  for (int i = 0; i < kSegmentTypeCount; ++i) {
    segment_mass_kg_[i] = table[i].mass_fraction * profile.mass_kg;
    segment_com_fraction_[i] = table[i].com_from_proximal;
    total_mass_kg_ += segment_mass_kg_[i] * (i >= int(Segment::upper_arm) ? 2.f : 1.f);
  }
  upper_arm_m_ = glm::length(rest_offsets_ls_[index_of(Joint::left_lower_arm)]);
  forearm_m_ = glm::length(rest_offsets_ls_[index_of(Joint::left_hand)]);
  thigh_m_ = glm::length(rest_offsets_ls_[index_of(Joint::left_lower_leg)]);
  shank_m_ = glm::length(rest_offsets_ls_[index_of(Joint::left_foot)]);

  tracking_.reset(standing, params.grip_to_wrist_m);
  hips_heading_ws_ = body_heading_ws();
  turn_heading_ws_ = body_heading_ws();
  stance_half_width_m_ = params.stance_width_m > 0.f
                             ? 0.5f * params.stance_width_m
                             : std::fabs(rest_offsets_ls_[index_of(Joint::left_upper_leg)].x);
  // Feet under the hips, planted, facing the body's heading.
  const glm::quat head_rot = standing.hmd.orientation_ws * kYawPi;
  const glm::vec3 head_ws = standing.hmd.position_ws - head_rot * eye_offset_head_ls_;
  trunk_.reset({head_ws.x, ground + rest_offsets_ls_[index_of(Joint::hips)].y, head_ws.z});
  for (int f = 0; f < 2; ++f) {
    FootRuntime& foot = feet_[f];
    foot.position_ws = neutral_foot_ws(static_cast<Foot>(f));
    foot.target_ws = foot.position_ws;
    foot.heading_ws = body_heading_ws();
  }
  if (params.gait_mode == GaitMode::match) {
    const std::array<glm::vec3, 2> ankles = {feet_[0].position_ws + kUp * ankle_above_sole_m(0),
                                             feet_[1].position_ws + kUp * ankle_above_sole_m(1)};
    const glm::quat& q = standing.hmd.orientation_ws;
    const glm::vec3 to_wrist{0.f, 0.f, params.grip_to_wrist_m};
    match_.reset(
        standing_eye_height_m_, ground_y_m_, standing.hmd.position_ws, q,
        standing.left_controller.position_ws + standing.left_controller.orientation_ws * to_wrist,
        standing.right_controller.position_ws + standing.right_controller.orientation_ws * to_wrist,
        ankles);
  }
  calibrated_ = true;
  first_step_ = true;
  return CalibrationError::ok;
}

glm::vec3 BodySolver::neutral_foot_ws(Foot foot) const {
  const float side = foot == Foot::left ? stance_half_width_m_ : -stance_half_width_m_;
  // The avatar's left (+X) in world space is the heading turned a quarter clockwise from above.
  const glm::vec3 left_ws{body_heading_ws().z, 0.f, -body_heading_ws().x};
  glm::vec3 p = trunk_.hips_ws() + left_ws * side;
  p.y = ground_y_m_;
  return p;
}

void BodySolver::push_event(SolveOutput& out, Foot foot, StepEventKind kind, const glm::vec3& pos,
                            const glm::vec3& target) {
  if (out.event_count >= kMaxStepEvents) {
    return;  // cannot happen: at most two events per foot per tick
  }
  StepEvent& e = out.events[out.event_count++];
  e.foot = foot;
  e.kind = kind;
  e.position_ws = pos;
  e.target_ws = target;
}

void BodySolver::start_step(Foot which, const glm::vec3& target_in, SolveOutput& out) {
  FootRuntime& foot = feet_[int(which)];
  glm::vec3 target = target_in;
  target.y = ground_y_m_;
  if (params_.max_step_length_m > 0.f && params_.gait_step_duration_s <= 0.f) {
    // [embody] keep the target within reach of the hips.
    const glm::vec3 hips_ground{trunk_.hips_ws().x, ground_y_m_, trunk_.hips_ws().z};
    const glm::vec3 d = target - hips_ground;
    const float length = glm::length(d);
    if (length > params_.max_step_length_m) {
      target = hips_ground + d * (params_.max_step_length_m / length);
    }
  }
  const float magnitude = glm::length(target - foot.position_ws);
  if (magnitude < 1e-3f) {
    return;  // nothing to do; the foot stays planted
  }
  // Algorithm 4 lines 1-4: P0 = foot now, P2 = target, P1 = midpoint raised by the magnitude.
  foot.state = FootState::stepping;
  foot.start_ws = foot.position_ws;
  foot.target_ws = target;
  float height = params_.step_height_factor * magnitude;
  if (params_.max_step_height_m > 0.f) {
    height = std::min(height, params_.max_step_height_m);
  }
  foot.apex_ws = 0.5f * (foot.start_ws + target);
  foot.apex_ws.y = ground_y_m_ + height;
  foot.start_heading_ws = foot.heading_ws;
  foot.target_heading_ws = foot.heading_ws;
  foot.t = 0.f;
  foot.elapsed_s = 0.f;
  foot.speed_modifier = magnitude;  // remembered |P0P2|; the modifier itself is per tick
  push_event(out, which, StepEventKind::step_started, foot.position_ws, target);
}

void BodySolver::start_reset(Foot which, SolveOutput& out) {
  // Algorithm 5 line 1: disable control over the foot.
  FootRuntime& foot = feet_[int(which)];
  foot.state = FootState::resetting;
  foot.start_ws = foot.position_ws;
  foot.target_ws = neutral_foot_ws(which);
  foot.start_heading_ws = foot.heading_ws;
  foot.t = 0.f;
  foot.elapsed_s = 0.f;
  push_event(out, which, StepEventKind::reset_started, foot.position_ws, foot.target_ws);
}

void BodySolver::take_match_feet(SolveOutput& out) {
  const MatchGaitOutput& m = match_out_;
  for (int f = 0; f < 2; ++f) {
    FootRuntime& foot = feet_[f];
    const Foot which = static_cast<Foot>(f);
    foot.position_ws = m.ankle_ws[f] - kUp * ankle_above_sole_m(f);
    foot.position_ws.y = std::max(foot.position_ws.y, ground_y_m_);
    const glm::vec3 toes = flat(m.toe_ws[f] - m.ankle_ws[f]);
    if (glm::dot(toes, toes) > 1e-6f) {
      foot.heading_ws = toes / glm::length(toes);
    }
    foot.state = m.planted[f] ? FootState::planted : FootState::stepping;
    foot.target_ws = foot.position_ws;
    foot.t = 0.f;
    if (m.lifted[f]) {
      push_event(out, which, StepEventKind::step_started, foot.position_ws, foot.position_ws);
    }
    if (m.landed[f]) {
      push_event(out, which, StepEventKind::step_landed, foot.position_ws, foot.position_ws);
    }
  }
}

void BodySolver::advance_feet(float dt_s, SolveOutput& out) {
  for (int f = 0; f < 2; ++f) {
    FootRuntime& foot = feet_[f];
    const Foot which = static_cast<Foot>(f);
    if (foot.state == FootState::stepping) {
      // Algorithm 4 line 6: t += dt * (10 |step| + 10 |HMD speed|), at least dt / 1 s.
      const float modifier =
          params_.gait_step_duration_s > 0.f
              ? foot.speed_modifier  // [embody] 1 / the step's duration, set at its start
              : step_speed_modifier(foot.speed_modifier, tracking_.frame().hmd_speed_mps,
                                    params_.step_length_factor, params_.hmd_speed_factor,
                                    params_.max_step_duration_s);
      foot.t += dt_s * modifier;
      foot.elapsed_s += dt_s;
      // §2.4 rule 2: land no later than max_step_duration_s (the tolerance absorbs float sums).
      if (foot.t >= 1.f || foot.elapsed_s >= params_.max_step_duration_s - 1e-4f) {
        foot.t = 1.f;
        foot.position_ws = foot.target_ws;  // exactly the target, on the ground
        foot.heading_ws = foot.target_heading_ws;
        foot.state = FootState::planted;
        cooldown_s_ = params_.step_cooldown_s;
        push_event(out, which, StepEventKind::step_landed, foot.position_ws, foot.target_ws);
      } else {
        const float u = params_.step_easing ? smoothstep01(foot.t) : foot.t;
        foot.position_ws = quadratic_bezier(foot.start_ws, foot.apex_ws, foot.target_ws, u);
        foot.heading_ws = mix_headings(foot.start_heading_ws, foot.target_heading_ws, u);
      }
    } else if (foot.state == FootState::resetting) {
      // Algorithm 5 line 2: wait, while the uncontrolled foot falls back to neutral.
      foot.elapsed_s += dt_s;
      foot.target_ws = neutral_foot_ws(which);
      if (foot.elapsed_s >= params_.reset_duration_s - 1e-4f) {
        // Lines 3-5: control back, rotation to neutral, target = where the foot is.
        foot.position_ws = foot.target_ws;
        foot.heading_ws = body_heading_ws();
        foot.t = 1.f;
        foot.state = FootState::planted;
        push_event(out, which, StepEventKind::reset_ended, foot.position_ws, foot.target_ws);
      } else {
        foot.t = foot.elapsed_s / params_.reset_duration_s;
        foot.position_ws = glm::mix(foot.start_ws, foot.target_ws, smoothstep01(foot.t));
        foot.heading_ws = mix_headings(foot.start_heading_ws, body_heading_ws(), foot.t);
      }
    }
  }
}

InputError BodySolver::step(float dt_s, const TrackingInput& input, SolveOutput& out) {
  if (!calibrated_) {
    return InputError::not_calibrated;
  }
  if (!std::isfinite(dt_s) || dt_s <= 0.f || dt_s > 0.25f) {
    return InputError::bad_dt;
  }
  if (const InputError e = validate(input); e != InputError::ok) {
    return e;
  }
  out.event_count = 0;
  out.ik_unreachable_mask = 0;

  // --- Tracking filter: held poses, wrists, HMD speed and heading. -----------------------------
  const TrackedFrame& frame = tracking_.update(params_, dt_s, input);
  const std::uint8_t mask = frame.valid_mask;
  const bool lost = frame.lost;
  const Pose& hmd = frame.hmd;
  const std::array<glm::vec3, 2>& wrist_ws = frame.wrist_ws;

  if (params_.gait_bob_min_m > 0.f) {
    // [embody] Head bob: a minimum of the HMD height after a real fall is a gait event.
    const float y = hmd.position_ws.y;
    const float vy = first_step_ ? 0.f : (y - bob_prev_y_) / dt_s;
    bob_prev_y_ = y;
    const float previous = bob_velocity_;
    bob_velocity_ += (vy - bob_velocity_) * (dt_s / (0.05f + dt_s));
    bob_since_min_s_ += dt_s;
    bob_peak_y_ = std::max(bob_peak_y_, y);
    if (bob_pending_s_ >= 0.f) {
      bob_pending_s_ -= dt_s;
      if (bob_pending_s_ < -0.3f) {
        bob_pending_s_ = -1.f;  // missed (a foot was still moving): forget it
      }
    }
    if (previous < 0.f && bob_velocity_ >= 0.f && bob_since_min_s_ > 0.3f &&
        bob_peak_y_ - y >= params_.gait_bob_min_m && glm::length(hmd_velocity_ws()) > 0.25f) {
      bob_pending_s_ = params_.gait_bob_delay_s;
      bob_period_s_ = std::min(bob_since_min_s_, 0.8f);
      bob_since_min_s_ = 0.f;
      bob_peak_y_ = y;
    }
  }

  if (phase_lock_enabled()) {
    lock_since_event_s_ += dt_s;
    lock_next_lift_s_ -= dt_s;
  }
  hand_event_interval_s_ = 0.f;
  if (params_.gait_hand_swing_min_m > 0.f && (mask & kLeftValid) && (mask & kRightValid)) {
    track_hand_swing(dt_s, wrist_ws[0], wrist_ws[1]);
  }

  // --- Feet: advance steps and resets; a tracking loss resets both feet (§2.4.2). ---------------
  // [match] Or the match gait moves them (and the pelvis, below).
  // (Detaching the database after calibration falls back to the rules.)
  const bool matching = params_.gait_mode == GaitMode::match && motion_db_ != nullptr;
  if (matching) {
    match_.step(*motion_db_, params_, dt_s, hmd.position_ws, hmd.orientation_ws, wrist_ws[0],
                wrist_ws[1], match_imbalanced_, match_out_);
    take_match_feet(out);
  } else {
    advance_feet(dt_s, out);
    if (lost && params_.reset_on_tracking_loss) {
      start_reset(Foot::left, out);
      start_reset(Foot::right, out);
    }
  }
  if (cooldown_s_ > 0.f) {
    cooldown_s_ = std::max(0.f, cooldown_s_ - dt_s);
  }
  const glm::vec3 cop_ws = 0.5f * (feet_[0].position_ws + feet_[1].position_ws);

  // --- Upper body: head on the HMD, neck below it, hips on a spring-damper (§2). ----------------
  SolverParams const& p = params_;
  turn_heading_ws_ = p.turn_heading_tau_s > 0.f ? mix_headings(turn_heading_ws_, body_heading_ws(),
                                                               dt_s / (p.turn_heading_tau_s + dt_s))
                                                : body_heading_ws();
  if (matching) {
    hips_heading_ws_ = match_out_.pelvis_forward_ws;  // [match] the captured pelvis' heading
  } else if (p.hips_yaw_feet_weight > 0.f) {
    // [embody] trunk twist: the pelvis turns part-way between the feet and the head.
    const glm::vec3 feet_heading = mix_headings(feet_[0].heading_ws, feet_[1].heading_ws, 0.5f);
    const glm::vec3 h = glm::dot(feet_heading, body_heading_ws()) > -0.5f
                            ? mix_headings(body_heading_ws(), feet_heading, p.hips_yaw_feet_weight)
                            : body_heading_ws();
    hips_heading_ws_ = h;
  } else {
    hips_heading_ws_ = body_heading_ws();
  }
  const glm::quat body_rot = heading_rotation(hips_heading_ws_);
  const TrunkBody trunk_body{rest_offsets_ls_, eye_offset_head_ls_, standing_eye_height_m_,
                             ground_y_m_};
  const TrunkPose trunk = trunk_.place(p, trunk_body, dt_s, frame, body_rot, first_step_);
  const glm::vec3& head_ws = trunk.head_ws;
  const glm::quat& head_rot = trunk.head_rot;
  const glm::vec3& neck_ws = trunk.neck_ws;
  const glm::quat& neck_rot = trunk.neck_rot;
  const float trunk_m = trunk.trunk_m;
  if (matching) {
    // [match] The pelvis where the matched frame has it: its hip joints' midpoint on the target.
    const glm::vec3 mid_hips_ls = 0.5f * (rest_offsets_ls_[index_of(Joint::left_upper_leg)] +
                                          rest_offsets_ls_[index_of(Joint::right_upper_leg)]);
    trunk_.set_hips(match_out_.pelvis_ws - body_rot * mid_hips_ls, trunk.hips_target_ws);
  } else {
    trunk_.follow(p, dt_s, trunk.hips_target_ws, first_step_);
    if (first_step_ && p.settle_on_first_tick) {
      // [embody] The planted feet start under the pelvis where this tick puts it.
      for (int f = 0; f < 2; ++f) {
        FootRuntime& foot = feet_[f];
        if (foot.state == FootState::planted) {
          foot.position_ws = neutral_foot_ws(static_cast<Foot>(f));
          foot.target_ws = foot.position_ws;
        }
      }
    }
  }
  const glm::vec3& hips_ws = trunk_.hips_ws();

  // --- Pose every joint (world space). -----------------------------------------------------------
  auto& w = out.world;
  w[index_of(Joint::hips)] = {hips_ws, body_rot};
  const glm::vec3 trunk_axis = safe_normalize(neck_ws - hips_ws, kUp);
  const float trunk_scale = glm::length(neck_ws - hips_ws) / trunk_m;
  const glm::quat trunk_rot =
      rotation_from_axes(RestFrame::trunk, trunk_axis, body_rot * glm::vec3(1.f, 0.f, 0.f));
  // [embody] With the trunk twist the pelvis turns part-way to the feet, but the shoulders keep
  // the body's (the HMD's) heading: the spine twists between them. Otherwise every step that
  // turns a foot would swing the shoulders and the elbows' pole with the pelvis.
  const bool twisted = p.hips_yaw_feet_weight > 0.f;
  glm::quat upper_rot = trunk_rot;
  if (twisted) {
    // The yaw a from the pelvis' heading to the body's (cos a = h.b, sin a = h.z b.x - h.x b.z),
    // its half-angle quaternion turned from +Y onto the trunk's axis: a twist, with no second
    // frame from axes.
    const glm::vec3& h = hips_heading_ws_;
    const glm::vec3& b = body_heading_ws();
    const glm::quat yaw = yaw_rotation(h.x * b.x + h.z * b.z, h.z * b.x - h.x * b.z);
    upper_rot = glm::quat(yaw.w, trunk_axis * yaw.y) * trunk_rot;
  }
  // Twisted, the elbows' pole is set in the chest's frame: its forward and left on the ground.
  const glm::vec3& chest_forward_ws = body_heading_ws();
  const glm::vec3 chest_left_ws{chest_forward_ws.z, 0.f, -chest_forward_ws.x};
  {
    glm::vec3 at = hips_ws;
    for (Joint j : {Joint::spine, Joint::chest, Joint::upper_chest, Joint::neck}) {
      at += trunk_rot * (rest_offsets_ls_[index_of(j)] * trunk_scale);
      w[index_of(j)] = {at, j == Joint::upper_chest ? upper_rot : trunk_rot};
    }
    w[index_of(Joint::neck)] = {neck_ws, neck_rot};
    w[index_of(Joint::head)] = {head_ws, head_rot};
  }

  // Arms: shoulders fixed to the upper chest, two-bone IK to the wrist with an elbow pole.
  const glm::vec3& upper_chest_ws = w[index_of(Joint::upper_chest)].position;
  for (int side = 0; side < 2; ++side) {
    const Side which = static_cast<Side>(side);
    const float s = side == 0 ? 1.f : -1.f;
    const int shoulder =
        side == 0 ? index_of(Joint::left_shoulder) : index_of(Joint::right_shoulder);
    const bool tracked = (mask & (side == 0 ? kLeftValid : kRightValid)) != 0;
    const Pose& controller = side == 0 ? frame.left : frame.right;
    w[shoulder] = {upper_chest_ws + upper_rot * rest_offsets_ls_[shoulder], upper_rot};
    const glm::vec3 upper_arm_ws =
        w[shoulder].position + upper_rot * rest_offsets_ls_[shoulder + 1];
    glm::vec3 wrist_target;
    glm::quat hand_rot;
    if (tracked) {
      wrist_target = wrist_ws[side];
      hand_rot = controller.orientation_ws * hand_from_grip(which);
    } else {
      // Untracked: the arm hangs relaxed at the side.
      wrist_target = upper_arm_ws + upper_rot * glm::vec3(0.f, -0.97f * (upper_arm_m_ + forearm_m_),
                                                          0.05f * stature_m_);
      hand_rot = upper_rot * glm::quat(0.70710678f, 0.f, 0.f, -0.70710678f * s);
    }
    const glm::vec3 rest_axis{s, 0.f, 0.f};
    const RestFrame arm_frame = side == 0 ? RestFrame::left_arm : RestFrame::right_arm;
    glm::vec3 pole = twisted ? chest_left_ws * (0.4f * s) - kUp - chest_forward_ws * 0.6f
                             : body_rot * glm::vec3(0.4f * s, -1.f, -0.6f);
    if (tracked && p.elbow_from_controller > 0.f) {
      // [embody] The grip's +Z runs back along the forearm: the elbow is about a forearm behind
      // the wrist, which says which way the arm bends better than any fixed pole (a fixed pole
      // nearly along a hanging arm flips the elbow from one tick to the next).
      const glm::quat& q = controller.orientation_ws;  // its +Z axis: R's third column
      const glm::vec3 grip_z{2.f * (q.x * q.z + q.w * q.y), 2.f * (q.y * q.z - q.w * q.x),
                             1.f - 2.f * (q.x * q.x + q.y * q.y)};
      const glm::vec3 elbow_guess = wrist_target + grip_z * forearm_m_;
      // Not normalised: only the part of a pole across the shoulder-wrist line counts, and the
      // guess's part is the guessed elbow's distance from that line, so an arm the guess says is
      // straight leaves the bend to the fixed pole instead of to noise.
      // (The fixed pole is (0.4, -1, -0.6) in the chest's or the pelvis' frame: 1.2329 long.)
      pole = pole * (0.811107f * (1.f - p.elbow_from_controller) * upper_arm_m_) +
             (elbow_guess - upper_arm_ws) * p.elbow_from_controller;
      // Low-passed: a wrist's twist moves the guess faster than an elbow moves.
      glm::vec3& smoothed = elbow_pole_ws_[side];
      smoothed = first_step_ || glm::dot(smoothed, smoothed) < 1e-8f
                     ? pole
                     : smoothed + (pole - smoothed) * (dt_s / (p.elbow_pole_tau_s + dt_s));
      pole = smoothed;
    }
    const TwoBoneIkResult ik = solve_two_bone_ik(upper_arm_ws, wrist_target, upper_arm_m_,
                                                 forearm_m_, pole, upper_rot * rest_axis);
    if (!ik.reached) {
      out.ik_unreachable_mask |= side == 0 ? kIkLeftArm : kIkRightArm;
    }
    const glm::vec3 upper_dir = safe_normalize(ik.mid_ws - upper_arm_ws, upper_rot * rest_axis);
    const glm::vec3 lower_dir = safe_normalize(ik.end_ws - ik.mid_ws, upper_dir);
    const glm::vec3 bend = (ik.mid_ws - upper_arm_ws) - (ik.end_ws - upper_arm_ws) * 0.5f;
    w[shoulder + 1] = {upper_arm_ws, rotation_from_axes(arm_frame, upper_dir, bend)};
    w[shoulder + 2] = {ik.mid_ws, rotation_from_axes(arm_frame, lower_dir, bend)};
    w[shoulder + 3] = {ik.end_ws, hand_rot};
  }

  // Legs: hip joints on the pelvis, two-bone IK to the ankle above the foot's ground point.
  for (int side = 0; side < 2; ++side) {
    const int upper_leg =
        side == 0 ? index_of(Joint::left_upper_leg) : index_of(Joint::right_upper_leg);
    const FootRuntime& foot = feet_[side];
    const glm::quat foot_rot = heading_rotation(foot.heading_ws);
    const glm::vec3 hip_ws = hip_joint_ws(side, hips_ws, body_rot);
    glm::vec3 ankle_target = foot.position_ws + kUp * ankle_above_sole_m(side);
    glm::vec3 pole = foot_rot * glm::vec3(0.f, 0.f, 1.f) + body_rot * glm::vec3(0.f, 0.f, 1.f);
    if (matching) {
      // [match] The knee bends towards the captured knee (the fixed pole only breaks a tie).
      pole = match_out_.knee_ws[side] - 0.5f * (hip_ws + ankle_target) + pole * 0.01f;
    }
    if (p.leg_ik_softness_m > 0.f) {
      // [embody] Soft IK: near full extension the knee keeps a little bend instead of popping.
      const glm::vec3 reach = ankle_target - hip_ws;
      const float distance = glm::length(reach);
      const float soft = soft_reach_m(distance, thigh_m_ + shank_m_, p.leg_ik_softness_m);
      if (soft < distance) {
        ankle_target = hip_ws + reach * (soft / distance);
      }
    }
    const TwoBoneIkResult ik =
        solve_two_bone_ik(hip_ws, ankle_target, thigh_m_, shank_m_, pole, -kUp);
    if (!ik.reached) {
      out.ik_unreachable_mask |= side == 0 ? kIkLeftLeg : kIkRightLeg;
    }
    const glm::vec3 thigh_dir = safe_normalize(ik.mid_ws - hip_ws, -kUp);
    const glm::vec3 shank_dir = safe_normalize(ik.end_ws - ik.mid_ws, thigh_dir);
    const glm::vec3 bend = (ik.mid_ws - hip_ws) - (ik.end_ws - hip_ws) * 0.5f + pole * 1e-3f;
    w[upper_leg] = {hip_ws, rotation_from_axes(RestFrame::leg, thigh_dir, bend)};
    w[upper_leg + 1] = {ik.mid_ws, rotation_from_axes(RestFrame::leg, shank_dir, bend)};
    w[upper_leg + 2] = {ik.end_ws, foot_rot};
    w[upper_leg + 3] = {ik.end_ws + foot_rot * rest_offsets_ls_[upper_leg + 3], foot_rot};
  }

  // --- Balance (§2.1-2.3, Algorithms 1-3). -------------------------------------------------------
  compute_com(out);
  first_step_ = false;
  out.cop_ws = cop_ws;
  evaluate_balance(out);

  // --- Outputs. ----------------------------------------------------------------------------------
  out.hmd_speed_mps = tracking_.frame().hmd_speed_mps;
  out.ground_y_m = ground_y_m_;
  for (int f = 0; f < 2; ++f) {
    const FootRuntime& foot = feet_[f];
    FootOutput& fo = out.feet[f];
    fo.state = foot.state;
    fo.progress = foot.state == FootState::planted ? 0.f : foot.t;
    fo.position_ws = foot.position_ws;
    fo.target_ws = foot.state == FootState::planted ? foot.position_ws : foot.target_ws;
    fo.heading_ws = foot.heading_ws;
  }
  out.local[0] = w[0];
  for (int i = 1; i < kJointCount; ++i) {
    const JointTransform& parent = w[kHumanoidParents[i]];
    const glm::quat inverse_parent = glm::conjugate(parent.rotation);
    out.local[i].rotation = inverse_parent * w[i].rotation;
    out.local[i].position = inverse_parent * (w[i].position - parent.position);
  }
  return InputError::ok;
}

glm::vec3 BodySolver::hip_joint_ws(int side, const glm::vec3& hips_ws,
                                   const glm::quat& hips_rot) const {
  const int upper_leg =
      side == 0 ? index_of(Joint::left_upper_leg) : index_of(Joint::right_upper_leg);
  return hips_ws + hips_rot * rest_offsets_ls_[upper_leg];
}

float BodySolver::ankle_above_sole_m(int side) const {
  // The toes' rest offset below the ankle is 0.7 of the ankle's height (the toes sit 0.3 up).
  const int toes = side == 0 ? index_of(Joint::left_toes) : index_of(Joint::right_toes);
  return -rest_offsets_ls_[toes].y / 0.7f;
}

void BodySolver::compute_com(SolveOutput& out) const {
  // §2.1: COM = Σ m_i P_i / Σ m_i with P_i each segment's own COM, placed along the segment by
  // de Leva's longitudinal CM positions (body_profile.cpp).
  const auto& w = out.world;
  const auto pos = [&](Joint j) { return w[index_of(j)].position; };
  const auto along = [&](Segment s, const glm::vec3& proximal, const glm::vec3& distal) {
    return proximal + segment_com_fraction_[int(s)] * (distal - proximal);
  };
  glm::vec3 sum{0.f};
  const auto add = [&](Segment s, const glm::vec3& p) { sum += segment_mass_kg_[int(s)] * p; };
  const glm::vec3 vertex =
      pos(Joint::head) + w[index_of(Joint::head)].rotation * glm::vec3(0.f, head_length_m_, 0.f);
  add(Segment::head, along(Segment::head, vertex, pos(Joint::head)));
  add(Segment::upper_trunk, along(Segment::upper_trunk, pos(Joint::neck), pos(Joint::chest)));
  add(Segment::middle_trunk, along(Segment::middle_trunk, pos(Joint::chest), pos(Joint::spine)));
  add(Segment::lower_trunk, along(Segment::lower_trunk, pos(Joint::spine), pos(Joint::hips)));
  const float hand_m = hand_m_;
  const float foot_m = foot_m_;
  for (int side = 0; side < 2; ++side) {
    const int ua = side == 0 ? index_of(Joint::left_upper_arm) : index_of(Joint::right_upper_arm);
    const float s = side == 0 ? 1.f : -1.f;
    add(Segment::upper_arm, along(Segment::upper_arm, w[ua].position, w[ua + 1].position));
    add(Segment::forearm, along(Segment::forearm, w[ua + 1].position, w[ua + 2].position));
    const glm::vec3 met3 =
        w[ua + 2].position + w[ua + 2].rotation * glm::vec3(s * hand_m, 0.f, 0.f);
    add(Segment::hand, along(Segment::hand, w[ua + 2].position, met3));
    const int ul = side == 0 ? index_of(Joint::left_upper_leg) : index_of(Joint::right_upper_leg);
    add(Segment::thigh, along(Segment::thigh, w[ul].position, w[ul + 1].position));
    add(Segment::shank, along(Segment::shank, w[ul + 1].position, w[ul + 2].position));
    const glm::quat& foot_rot = w[ul + 2].rotation;
    const glm::vec3 sole = feet_[side].position_ws;
    const glm::vec3 heel = sole + foot_rot * glm::vec3(0.f, 0.f, -0.25f * foot_m);
    const glm::vec3 toe_tip = sole + foot_rot * glm::vec3(0.f, 0.f, 0.75f * foot_m);
    add(Segment::foot, along(Segment::foot, heel, toe_tip));
  }
  out.com_ws = sum / total_mass_kg_;
}

glm::vec3 BodySolver::gait_landing_target(int foot, float landing_in_s) const {
  // Beside where the pelvis will be when the foot lands, plus the lead: the foot stays planted
  // while the body passes over it, so it lands ahead by half the distance covered meanwhile.
  const glm::vec3 root{trunk_.hips_ws().x, ground_y_m_, trunk_.hips_ws().z};
  const glm::vec3 left_ws{body_heading_ws().z, 0.f, -body_heading_ws().x};
  const glm::vec3 velocity = flat(hmd_velocity_ws());
  const glm::vec3 landing_root = root + velocity * landing_in_s;
  glm::vec3 target = landing_root +
                     left_ws * (foot == 0 ? stance_half_width_m_ : -stance_half_width_m_) +
                     velocity * (params_.gait_stance_lead_share * lock_period_s_);
  if (params_.max_step_length_m > 0.f) {
    const glm::vec3 d = target - landing_root;
    const float length = glm::length(d);
    if (length > params_.max_step_length_m) {
      target = landing_root + d * (params_.max_step_length_m / length);
    }
  }
  return target;
}

void BodySolver::track_hand_swing(float dt_s, const glm::vec3& left_wrist_ws,
                                  const glm::vec3& right_wrist_ws) {
  // [embody] Hand-swing gait phase: the extremes of the hands' fore-aft separation, found with
  // the same hysteresis detector as the head-bob peaks.
  const SolverParams& p = params_;
  const float separation = glm::dot(flat(left_wrist_ws - right_wrist_ws), body_heading_ws());
  hand_centre_m_ = first_step_ ? separation
                               : hand_centre_m_ + (separation - hand_centre_m_) *
                                                      (dt_s / (p.gait_hand_centre_tau_s + dt_s));
  hand_since_extreme_s_ += dt_s;
  const ExtremeDetector::Confirmed extreme =
      hand_swing_.update(separation - hand_centre_m_, dt_s, p.gait_hand_hysteresis_m);
  if (!extreme.found) {
    return;
  }
  const float interval = hand_since_extreme_s_ - extreme.age_s;
  if (std::fabs(extreme.value - hand_previous_m_) >= p.gait_hand_swing_min_m &&
      glm::length(hmd_velocity_ws()) >= p.gait_lock_min_speed_mps) {
    // The left hand forward (a maximum): the right leg is forward, its foot landing.
    hand_event_interval_s_ = std::max(interval, 1e-3f);
    hand_event_foot_ = extreme.maximum ? 1 : 0;
  }
  hand_previous_m_ = extreme.value;
  hand_since_extreme_s_ = extreme.age_s;
}

void BodySolver::retarget_step(int which, float land_in_s) {
  // A re-timed swing lands somewhere else: where the pelvis will be then, plus the lead. The
  // Bézier is re-based so that the foot does not jump: with u the eased parameter now, the new
  // start P0' solves B(u) = (1-u)² P0' + 2u(1-u) P1' + u² P2' = the foot's position. Late in the
  // swing (u > 0.75) that would fling the foot, so the target is kept.
  FootRuntime& foot = feet_[which];
  const float u = params_.step_easing ? smoothstep01(foot.t) : foot.t;
  if (u > 0.75f) {
    return;
  }
  glm::vec3 target = gait_landing_target(which, land_in_s);
  target.y = ground_y_m_;
  glm::vec3 apex = 0.5f * (foot.start_ws + target);
  apex.y = foot.apex_ws.y;
  const float a = 1.f - u;
  foot.start_ws = (foot.position_ws - (2.f * u * a) * apex - (u * u) * target) / (a * a);
  foot.apex_ws = apex;
  foot.target_ws = target;
}

void BodySolver::hand_swing_event() {
  // A hand extreme names the foot that lands (hand_event_foot_) and when: gait_hand_lag_s after
  // the extreme. The time between extremes is a step period.
  const SolverParams& p = params_;
  lock_since_event_s_ = hand_since_extreme_s_;
  // The lock holds only after regular beats (gait_lock_tolerance): two intervals in a row, each
  // within the tolerance of the one before (not of the smoothed period, which needs several beats
  // to settle on a slow walk).
  const bool regular = std::fabs(hand_event_interval_s_ - hand_previous_interval_s_) <=
                       p.gait_lock_tolerance * hand_previous_interval_s_;
  hand_previous_interval_s_ = hand_event_interval_s_;
  lock_regular_peaks_ = regular ? std::uint8_t(std::min(lock_regular_peaks_ + 1, 255)) : 0;
  follow_step_period(hand_event_interval_s_);
  const float swing = p.gait_swing_share * lock_period_s_;
  // Walking backwards the foot forward of the body is the trailing one: the other one lands.
  const glm::vec3 travel = flat(hmd_velocity_ws());
  const bool backwards = glm::dot(travel, body_heading_ws()) < 0.f;
  const int landing = backwards ? 1 - hand_event_foot_ : hand_event_foot_;
  // When the foot should land, from now: negative when the extreme was confirmed after that
  // (the schedule keeps the true beat; a foot still in the air lands as soon as it can).
  const float beat_in = p.gait_hand_lag_s - hand_since_extreme_s_;
  const float land_in = std::max(beat_in, 0.04f);
  FootRuntime& lander = feet_[landing];
  FootRuntime& other = feet_[1 - landing];
  // In phase, the landing foot is the leading one (along the direction of travel).
  const bool lander_leads = glm::dot(flat(lander.position_ws - other.position_ws), travel) >= 0.f;
  if (lander.state == FootState::stepping) {
    // Re-timed to land on the beat (never faster than a tenth of a second: no teleporting feet).
    lander.speed_modifier = std::max(1.f - lander.t, 0.f) / std::max(land_in, 0.1f);
    retarget_step(landing, std::max(land_in, 0.1f));
    lock_next_foot_ = std::uint8_t(1 - landing);
    lock_next_lift_s_ = beat_in + lock_period_s_ - swing;
  } else if (!lander_leads) {
    // Out of phase: this foot is still behind. It steps next, as soon as both feet are down.
    lock_next_foot_ = std::uint8_t(landing);
    lock_next_lift_s_ = 0.f;
  } else if (other.state == FootState::stepping) {
    // It landed early and the other foot is already swinging: that one lands one period after
    // this beat, then this foot is next.
    other.speed_modifier = std::max(1.f - other.t, 0.f) / std::max(beat_in + lock_period_s_, 0.1f);
    retarget_step(1 - landing, std::max(beat_in + lock_period_s_, 0.1f));
    lock_next_foot_ = std::uint8_t(landing);
    lock_next_lift_s_ = beat_in + 2.f * lock_period_s_ - swing;
  } else {
    // It landed early: the other foot lifts so that it lands one period after this beat.
    lock_next_foot_ = std::uint8_t(1 - landing);
    lock_next_lift_s_ = beat_in + lock_period_s_ - swing;
  }
  lock_scheduled_ = true;
}

BodySolver::ExtremeDetector::Confirmed BodySolver::ExtremeDetector::update(float sample, float dt_s,
                                                                           float hysteresis) {
  age_s += dt_s;
  if (seeking_max ? sample >= value : sample <= value) {
    value = sample;
    age_s = 0.f;
    return {};
  }
  if ((seeking_max ? value - sample : sample - value) < hysteresis) {
    return {};
  }
  const Confirmed confirmed{true, value, age_s, seeking_max};
  seeking_max = !seeking_max;
  value = sample;
  age_s = 0.f;
  return confirmed;
}

void BodySolver::follow_step_period(float interval_s) {
  // The period follows the time between beats half-way (against one odd step); intervals that
  // are no step of a walk are ignored.
  if (interval_s > 0.3f && interval_s < 1.f) {
    lock_period_s_ += 0.5f * (std::clamp(interval_s, 0.3f, 0.9f) - lock_period_s_);
  }
}

bool BodySolver::phase_lock_enabled() const {
  return params_.gait_hand_swing_min_m > 0.f;
}

bool BodySolver::lock_is_on() const {
  const SolverParams& p = params_;
  return lock_since_event_s_ < p.gait_lock_timeout_periods * lock_period_s_ &&
         glm::length(hmd_velocity_ws()) >= p.gait_lock_min_speed_mps &&
         (p.gait_lock_tolerance <= 0.f || lock_regular_peaks_ >= 2);
}

BodySolver::GaitLock BodySolver::phase_locked_gait(SolveOutput& out) {
  const SolverParams& p = params_;
  const float swing_s = p.gait_swing_share * lock_period_s_;
  if (hand_event_interval_s_ > 0.f) {
    hand_swing_event();
  }
  if (!lock_is_on()) {
    lock_scheduled_ = false;
    return GaitLock::unlocked;
  }
  if (feet_[0].state != FootState::planted || feet_[1].state != FootState::planted) {
    return GaitLock::handled;  // a late foot delays the lift-off: never two feet up at once
  }
  if (!lock_scheduled_ || lock_next_lift_s_ > 0.f) {
    // Not yet: only a foot left far behind (the distance trigger, widened) steps before then.
    return GaitLock::waiting;
  }
  const int which = lock_next_foot_;
  lock_next_foot_ = std::uint8_t(1 - which);
  start_step(static_cast<Foot>(which), gait_landing_target(which, swing_s), out);
  FootRuntime& foot = feet_[which];
  if (foot.state == FootState::stepping) {
    foot.speed_modifier = 1.f / swing_s;
    foot.target_heading_ws = body_heading_ws();
  }
  last_stepped_ = std::uint8_t(which);
  // Free-running until the next maximum corrects it: the next lift-off one period later.
  lock_next_lift_s_ += lock_period_s_;
  return GaitLock::handled;
}

void BodySolver::evaluate_gait(SolveOutput& out) {
  const SolverParams& p = params_;
  const GaitLock lock = phase_lock_enabled() ? phase_locked_gait(out) : GaitLock::unlocked;
  if (lock == GaitLock::handled) {
    return;
  }
  const bool locked = lock == GaitLock::waiting;
  if (feet_[0].state != FootState::planted || feet_[1].state != FootState::planted ||
      cooldown_s_ > 0.f) {
    return;  // one foot always on the ground, as in the paper
  }
  // Each foot's spot: beside the pelvis on the ground, across the body's heading; where it will
  // be gait_predict_s from now decides whether the foot steps.
  const glm::vec3 root{trunk_.hips_ws().x, ground_y_m_, trunk_.hips_ws().z};
  const glm::vec3 left_ws{body_heading_ws().z, 0.f, -body_heading_ws().x};
  const glm::vec3 velocity = flat(hmd_velocity_ws());
  float best_score = 0.f;
  int best = -1;
  float scores[2] = {0.f, 0.f};
  float duration = p.gait_step_duration_s;
  float landing_s = duration;  // when the real foot will be down again, from now
  float trigger = std::max(p.gait_trigger_m, 1e-3f);
  bool bob_timed = false;
  if (locked) {
    trigger *= p.gait_bob_trigger_factor;  // the phase lock times the steps; this is a backstop
  } else if (p.gait_bob_min_m > 0.f && bob_since_min_s_ < 1.f) {
    // Walking with a head bob: steps start at the bob's minima, lasting most of a period.
    if (bob_pending_s_ >= -0.3f && bob_pending_s_ <= 0.f) {
      bob_timed = true;
      trigger = 0.05f;
      landing_s = std::max(bob_period_s_ - p.gait_bob_delay_s + bob_pending_s_, 0.25f);
      duration = std::clamp(p.gait_bob_step_share * landing_s, 0.2f, 0.6f);
    } else {
      trigger *= p.gait_bob_trigger_factor;
    }
  }
  // [embody] Walking, a planted foot the leg can no longer reach steps: it would hang in the air
  // behind the body.
  const bool reach_rule =
      p.gait_unreachable_step_m > 0.f && glm::length(velocity) >= p.gait_lock_min_speed_mps;
  const glm::quat hips_rot =
      reach_rule ? heading_rotation(hips_heading_ws_) : glm::quat(1.f, 0.f, 0.f, 0.f);
  for (int f = 0; f < 2; ++f) {
    const glm::vec3 spot = root + left_ws * (f == 0 ? stance_half_width_m_ : -stance_half_width_m_);
    const float error =
        glm::length(flat(spot + velocity * p.gait_predict_s - feet_[f].position_ws));
    float score = error / trigger;
    if (p.turn_in_place_rad > 0.f) {
      const float yaw = std::fabs(signed_angle_about_up(feet_[f].heading_ws, turn_heading_ws_));
      score = std::max(score, yaw / p.turn_in_place_rad);
    }
    if (reach_rule) {
      const glm::vec3 hip = hip_joint_ws(f, trunk_.hips_ws(), hips_rot);
      const glm::vec3 ankle = feet_[f].position_ws + kUp * ankle_above_sole_m(f);
      const float beyond = glm::length(ankle - hip) - (thigh_m_ + shank_m_);
      if (beyond > p.gait_unreachable_step_m) {
        score = std::max(score, 1.01f + beyond);
      }
    }
    if (f == last_stepped_) {
      score *= 0.7f;  // alternate feet when both would step
    }
    scores[f] = score;
    if (score > best_score) {
      best_score = score;
      best = f;
    }
  }
  if (p.gait_trailing_foot_on_bob && bob_timed && glm::dot(velocity, velocity) > 0.0625f) {
    // [embody] The minimum starts the trailing foot's step: the one furthest behind along the
    // direction of travel. A foot that landed ahead of its spot is passed by the body; stepping
    // it again would be a limp.
    const float behind0 = glm::dot(feet_[0].position_ws - feet_[1].position_ws, velocity);
    best = behind0 < 0.f ? 0 : 1;
    best_score = scores[best];
  }
  if (best < 0 || best_score <= 1.f) {
    return;
  }
  const Foot which = static_cast<Foot>(best);
  const glm::vec3 spot =
      root + left_ws * (best == 0 ? stance_half_width_m_ : -stance_half_width_m_);
  glm::vec3 target = spot + velocity * (landing_s + p.gait_lead_s);
  if (p.max_step_length_m > 0.f) {
    // Within reach of where the pelvis will be when the foot lands.
    const glm::vec3 landing_root = root + velocity * landing_s;
    const glm::vec3 d = target - landing_root;
    const float length = glm::length(d);
    if (length > p.max_step_length_m) {
      target = landing_root + d * (p.max_step_length_m / length);
    }
  }
  start_step(which, target, out);
  bob_pending_s_ = -1.f;
  FootRuntime& foot = feet_[best];
  if (foot.state == FootState::stepping) {
    foot.speed_modifier = 1.f / duration;
    foot.target_heading_ws = body_heading_ws();
  } else {
    foot.heading_ws = body_heading_ws();  // already in place: turn on the spot
  }
  last_stepped_ = std::uint8_t(best);
}

void BodySolver::evaluate_balance(SolveOutput& out) {
  const SolverParams& p = params_;
  const glm::vec3 cop = out.cop_ws;
  const glm::vec3& com = out.com_ws;
  const glm::vec3 q{com.x, ground_y_m_, com.z};
  out.q_ws = q;
  // Algorithm 1 line 1: θ = angle between COP->COM and the inverse of gravity.
  out.theta_rad = angle_from_up(com - cop);
  // Line 2: φ = signed angle from ImF (HMD forward on the ground) to ImD (COP -> Q).
  const glm::vec3 imf = body_heading_ws();
  const glm::vec3 imd = q - cop;
  out.phi_rad = signed_angle_about_up(imf, imd);
  out.imbalanced = out.theta_rad > p.theta_trigger_rad;
  if (p.gait_mode == GaitMode::match && motion_db_ != nullptr) {
    match_imbalanced_ = out.imbalanced;  // [match] the gait's guard reads it next tick
    return;
  }
  if (p.gait_step_duration_s > 0.f) {
    evaluate_gait(out);  // [embody] predictive gait instead of Algorithms 1-3
    return;
  }

  // "The avatar cannot initiate a new step while either of the feet are in motion" (§2.4).
  if (feet_[0].state != FootState::planted || feet_[1].state != FootState::planted ||
      cooldown_s_ > 0.f) {
    return;
  }
  const glm::vec3& left = feet_[0].position_ws;
  const glm::vec3& right = feet_[1].position_ws;
  if (out.imbalanced) {
    // Lines 4-15: φ's quadrant picks F_D; then Algorithm 2 (Check Distance).
    const Foot dynamic = dynamic_foot_for_phi(out.phi_rad);
    const Foot stat = dynamic == Foot::left ? Foot::right : Foot::left;
    const glm::vec3& fd = feet_[int(dynamic)].position_ws;
    const glm::vec3& fs = feet_[int(stat)].position_ws;
    const float fs_cop = glm::length(fs - cop);
    const float fd_cop = glm::length(fd - cop);
    if (fs_cop < p.check_distance_cop_m || fd_cop < p.check_distance_cop_m) {
      if (glm::length(flat(q - fs)) <= p.check_distance_q_m) {
        // Lines 2-5: F_D steps to the reflection of F_S through Q (Algorithm 3).
        start_step(dynamic, step_target(fs, q, ground_y_m_), out);
      } else {
        // Lines 6-9: F_S has drifted too far from Q; it steps instead, reflected about F_D.
        start_step(stat, step_target(fd, q, ground_y_m_), out);
      }
    } else {
      // Lines 12-17: both feet are far from COP: reset them (Algorithm 5).
      start_reset(Foot::left, out);
      start_reset(Foot::right, out);
    }
    if (p.foot_yaw_follows_body) {
      for (auto& foot : feet_) {
        if (foot.state == FootState::stepping) {
          foot.target_heading_ws = body_heading_ws();
        }
      }
    }
    return;
  }
  // Line 16-17 (and every balanced tick): the planted feet stay on the ground; nothing to move.

  if (p.max_stance_width_m > 0.f && glm::length(left - right) > p.max_stance_width_m) {
    // [embody] Max stance width: the foot farther from Q returns under its hip.
    const Foot far =
        glm::length(flat(q - left)) >= glm::length(flat(q - right)) ? Foot::left : Foot::right;
    start_step(far, neutral_foot_ws(far), out);
    if (feet_[int(far)].state == FootState::stepping) {
      feet_[int(far)].target_heading_ws = body_heading_ws();
    }
    return;
  }
  if (p.turn_in_place_rad > 0.f) {
    // [embody] Turn in place: the foot whose heading differs most from the body's steps round.
    const float dl = std::fabs(signed_angle_about_up(feet_[0].heading_ws, body_heading_ws()));
    const float dr = std::fabs(signed_angle_about_up(feet_[1].heading_ws, body_heading_ws()));
    if (std::max(dl, dr) > p.turn_in_place_rad) {
      const Foot turn = dl >= dr ? Foot::left : Foot::right;
      start_step(turn, neutral_foot_ws(turn), out);
      FootRuntime& foot = feet_[int(turn)];
      if (foot.state == FootState::stepping) {
        foot.target_heading_ws = body_heading_ws();
      } else {
        foot.heading_ws = body_heading_ws();  // already in place: turn on the spot
      }
    }
  }
}

}  // namespace embody::core
