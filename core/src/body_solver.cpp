// The per-avatar solver: calibration, and the tick as the list of its stages (tracking filter,
// trunk, gait, limbs, balance). docs/solver.md, "The stages of a tick", maps each stage to its
// header.
#include "embody/core/body_solver.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "heading.h"

namespace embody::core {
namespace {

using heading::heading_rotation;
using heading::kUp;

// Rotation of π about +Y: the HMD looks down -Z, the avatar's head down +Z (docs/conventions.md).
const glm::quat kYawPi{0.f, 0.f, 1.f, 0.f};
// The toes' rest offset lies this share of the ankle's height below the ankle (the toe joint sits
// the rest of it above the sole: humanoid_rest_offsets).
constexpr float kToesBelowAnkleShare = 0.7f;

}  // namespace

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
  const glm::vec3& heading = tracking_.frame().body_heading_ws;
  hips_heading_ws_ = heading;
  gait_body_.ground_y_m = ground;
  gait_body_.stance_half_width_m =
      params.stance_width_m > 0.f ? 0.5f * params.stance_width_m
                                  : std::fabs(rest_offsets_ls_[index_of(Joint::left_upper_leg)].x);
  for (int side = 0; side < 2; ++side) {
    const int upper_leg =
        side == 0 ? index_of(Joint::left_upper_leg) : index_of(Joint::right_upper_leg);
    const int toes = side == 0 ? index_of(Joint::left_toes) : index_of(Joint::right_toes);
    gait_body_.hip_joint_ls[side] = rest_offsets_ls_[upper_leg];
    gait_body_.ankle_above_sole_m[side] = -rest_offsets_ls_[toes].y / kToesBelowAnkleShare;
  }
  gait_body_.leg_m = thigh_m_ + shank_m_;
  // Feet under the hips, planted, facing the body's heading.
  const glm::quat head_rot = standing.hmd.orientation_ws * kYawPi;
  const glm::vec3 head_ws = standing.hmd.position_ws - head_rot * eye_offset_head_ls_;
  trunk_.reset({head_ws.x, ground + rest_offsets_ls_[index_of(Joint::hips)].y, head_ws.z});
  gait_.reset(gait_body_, trunk_.hips_ws(), heading);
  limbs_.reset();
  if (params.gait_mode == GaitMode::match) {
    const auto& feet = gait_.feet();
    const std::array<glm::vec3, 2> ankles = {
        feet[0].position_ws + kUp * gait_body_.ankle_above_sole_m[0],
        feet[1].position_ws + kUp * gait_body_.ankle_above_sole_m[1]};
    const glm::quat& q = standing.hmd.orientation_ws;
    const glm::vec3 to_wrist{0.f, 0.f, params.grip_to_wrist_m};
    match_.reset(
        standing_eye_height_m_, ground_y_m_, standing.hmd.position_ws, q,
        standing.left_controller.position_ws + standing.left_controller.orientation_ws * to_wrist,
        standing.right_controller.position_ws + standing.right_controller.orientation_ws * to_wrist,
        ankles, match_search_phase_ * params.match_search_interval_s);
  }
  calibrated_ = true;
  first_step_ = true;
  return CalibrationError::ok;
}

bool BodySolver::matching() const {
  return params_.gait_mode == GaitMode::match && motion_db_ != nullptr;
}

LimbsBody BodySolver::limbs_body() const {
  return {rest_offsets_ls_,
          stature_m_,
          upper_arm_m_,
          forearm_m_,
          thigh_m_,
          shank_m_,
          gait_body_.ankle_above_sole_m};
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
  const SolverParams& p = params_;
  out.event_count = 0;
  StepEventSink events{out.events, out.event_count};
  const bool match = matching();

  // 1. Tracking filter: held poses, wrists, HMD speed and the body's heading.
  const TrackedFrame& frame = tracking_.update(p, dt_s, input);

  // 3a. Gait, before the trunk (the pelvis' heading mixes the feet's): the timing, then the feet
  // move on, by the rules (Algorithms 4-5, a tracking loss resets both feet) or the match gait.
  gait_.track_rhythm(p, dt_s, frame, first_step_);
  if (match) {
    match_.step(*motion_db_, p, dt_s, frame.hmd.position_ws, frame.hmd.orientation_ws,
                frame.wrist_ws[0], frame.wrist_ws[1], match_imbalanced_, match_out_);
    gait_.follow_match(match_out_, dt_s, events);
    hips_heading_ws_ = match_out_.pelvis_forward_ws;  // the captured pelvis' heading
  } else {
    gait_.advance(p, dt_s, frame, trunk_.hips_ws(), events);
    hips_heading_ws_ = gait_.pelvis_heading_ws(p, frame.body_heading_ws);
  }
  const glm::vec3 cop_ws = gait_.cop_ws();

  // 2. Trunk: head on the HMD, neck below it, the pelvis on its spring-damper (or between where
  // the matched frame has it and where the trunk would put it).
  const TrunkBody trunk_body{rest_offsets_ls_, eye_offset_head_ls_, standing_eye_height_m_,
                             ground_y_m_};
  const TrunkPose trunk =
      trunk_.place(p, trunk_body, dt_s, frame, heading_rotation(hips_heading_ws_), first_step_);
  if (match) {
    // The matched frame's pelvis knows the legs but not this user's head pitch; the trunk's
    // target (under the neck, with the lean and crouch the head shows) knows the head but not the
    // legs. Their mix is better held out than either (docs/motion-matching.md, "The pelvis").
    const glm::vec3 mid_hips_ls = 0.5f * (rest_offsets_ls_[index_of(Joint::left_upper_leg)] +
                                          rest_offsets_ls_[index_of(Joint::right_upper_leg)]);
    const glm::vec3 matched_hips_ws = match_out_.pelvis_ws - trunk.hips_rot * mid_hips_ls;
    trunk_.set_hips(glm::mix(trunk.hips_target_ws, matched_hips_ws, p.match_pelvis_share),
                    trunk.hips_target_ws);
  } else {
    trunk_.follow(p, dt_s, trunk.hips_target_ws, first_step_);
    if (first_step_ && p.settle_on_first_tick) {
      gait_.settle(trunk_.hips_ws(), frame.body_heading_ws);
    }
  }

  // 4. Limbs: every joint posed on the trunk, the wrists and the feet.
  LimbTargets limb_targets;
  limb_targets.hips_ws = trunk_.hips_ws();
  limb_targets.hips_heading_ws = hips_heading_ws_;
  for (int f = 0; f < 2; ++f) {
    limb_targets.sole_ws[f] = gait_.feet()[f].position_ws;
    limb_targets.foot_heading_ws[f] = gait_.feet()[f].heading_ws;
  }
  limb_targets.knee_ws = match ? &match_out_.knee_ws : nullptr;
  out.ik_unreachable_mask =
      limbs_.pose(p, limbs_body(), dt_s, frame, trunk, limb_targets, first_step_, out.world);

  // 3b. Balance of the posed body (§2.1-2.3), and the gait's new steps from it.
  compute_com(out);
  first_step_ = false;
  const BalanceState balance =
      measure_balance(out.com_ws, cop_ws, frame.body_heading_ws, ground_y_m_, p.theta_trigger_rad);
  if (match) {
    match_imbalanced_ = balance.imbalanced;  // the match gait's guard reads it next tick
  } else {
    gait_.decide(p, balance, frame, trunk_.hips_ws(), hips_heading_ws_, events);
  }

  write_outputs(balance, out);
  return InputError::ok;
}

void BodySolver::write_outputs(const BalanceState& balance, SolveOutput& out) const {
  out.cop_ws = balance.cop_ws;
  out.q_ws = balance.q_ws;
  out.theta_rad = balance.theta_rad;
  out.phi_rad = balance.phi_rad;
  out.imbalanced = balance.imbalanced;
  out.hmd_speed_mps = tracking_.frame().hmd_speed_mps;
  out.ground_y_m = ground_y_m_;
  for (int f = 0; f < 2; ++f) {
    const GaitFoot& foot = gait_.feet()[f];
    FootOutput& fo = out.feet[f];
    fo.state = foot.state;
    fo.progress = foot.state == FootState::planted ? 0.f : foot.t;
    fo.position_ws = foot.position_ws;
    fo.target_ws = foot.state == FootState::planted ? foot.position_ws : foot.target_ws;
    fo.heading_ws = foot.heading_ws;
  }
  const auto& w = out.world;
  out.local[0] = w[0];
  for (int i = 1; i < kJointCount; ++i) {
    const JointTransform& parent = w[kHumanoidParents[i]];
    const glm::quat inverse_parent = glm::conjugate(parent.rotation);
    out.local[i].rotation = inverse_parent * w[i].rotation;
    out.local[i].position = inverse_parent * (w[i].position - parent.position);
  }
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
    const glm::vec3 sole = gait_.feet()[side].position_ws;
    const glm::vec3 heel = sole + foot_rot * glm::vec3(0.f, 0.f, -0.25f * foot_m);
    const glm::vec3 toe_tip = sole + foot_rot * glm::vec3(0.f, 0.f, 0.75f * foot_m);
    add(Segment::foot, along(Segment::foot, heel, toe_tip));
  }
  out.com_ws = sum / total_mass_kg_;
}

}  // namespace embody::core
