// The limbs stage: the spine on the trunk's line, two-bone IK arms and legs (the paper's §2).
#include "embody/core/limbs.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

#include "embody/core/two_bone_ik.h"
#include "heading.h"

namespace embody::core {
namespace {

using heading::heading_rotation;
using heading::kUp;
using heading::yaw_rotation;

// 1 / |(kElbowPoleOut, kElbowPoleDown, kElbowPoleBack)|: the fixed pole scaled to unit length
// where it is blended with the controller's guess (a literal: the tick spends no sqrt on it).
constexpr float kElbowPoleInverseLength = 0.811107f;
// An untracked arm hangs relaxed: the wrist this share of the arm's length below the shoulder
// (a hanging arm is not quite straight) ...
constexpr float kHangingArmReachShare = 0.97f;
// ... and this share of stature in front of it (the hands hang a little forward of the thighs).
constexpr float kHangingArmForwardShare = 0.05f;
// cos and sin of 45°: half of the quarter turn about the forearm that turns a hanging hand's palm
// towards the thigh.
constexpr float kHalfSqrt2 = 0.70710678f;
// [match] The fixed knee pole's weight beside the captured knee: it only breaks a tie when the
// captured knee lies on the hip-ankle line.
constexpr float kMatchKneeTieBreak = 0.01f;
// A straight leg has no bend to orient the thigh by: this much of the pole decides it.
constexpr float kStraightLegPoleShare = 1e-3f;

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
// Computed once (the same bits every call; glm::quat_cast is not constexpr).
const glm::quat& hand_from_grip(Side side) {
  static const glm::quat left = glm::quat_cast(
      glm::mat3(glm::vec3(0.f, 0.f, -1.f), glm::vec3(-1.f, 0.f, 0.f), glm::vec3(0.f, 1.f, 0.f)));
  static const glm::quat right = glm::quat_cast(
      glm::mat3(glm::vec3(0.f, 0.f, 1.f), glm::vec3(1.f, 0.f, 0.f), glm::vec3(0.f, 1.f, 0.f)));
  return side == Side::left ? left : right;
}

}  // namespace

std::uint8_t Limbs::pose(const SolverParams& p, const LimbsBody& body, float dt_s,
                         const TrackedFrame& frame, const TrunkPose& trunk,
                         const LimbTargets& targets, bool first_tick,
                         std::span<JointTransform, kJointCount> w) {
  const auto& rest = body.rest_offsets_ls;
  const glm::vec3& hips_ws = targets.hips_ws;
  const glm::quat& body_rot = trunk.hips_rot;
  std::uint8_t unreachable = 0;

  // The spine: spine, chest and upper chest along the pelvis -> neck line, scaled to it.
  w[index_of(Joint::hips)] = {hips_ws, body_rot};
  const glm::vec3 trunk_axis = safe_normalize(trunk.neck_ws - hips_ws, kUp);
  const float trunk_scale = glm::length(trunk.neck_ws - hips_ws) / trunk.trunk_m;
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
    const glm::vec3& h = targets.hips_heading_ws;
    const glm::vec3& b = frame.body_heading_ws;
    const glm::quat yaw = yaw_rotation(h.x * b.x + h.z * b.z, h.z * b.x - h.x * b.z);
    upper_rot = glm::quat(yaw.w, trunk_axis * yaw.y) * trunk_rot;
  }
  // Twisted, the elbows' pole is set in the chest's frame: its forward and left on the ground.
  const glm::vec3& chest_forward_ws = frame.body_heading_ws;
  const glm::vec3 chest_left_ws = heading::left_of(chest_forward_ws);
  {
    glm::vec3 at = hips_ws;
    for (Joint j : {Joint::spine, Joint::chest, Joint::upper_chest, Joint::neck}) {
      at += trunk_rot * (rest[index_of(j)] * trunk_scale);
      w[index_of(j)] = {at, j == Joint::upper_chest ? upper_rot : trunk_rot};
    }
    w[index_of(Joint::neck)] = {trunk.neck_ws, trunk.neck_rot};
    w[index_of(Joint::head)] = {trunk.head_ws, trunk.head_rot};
  }

  // Arms: shoulders fixed to the upper chest, two-bone IK to the wrist with an elbow pole.
  const glm::vec3& upper_chest_ws = w[index_of(Joint::upper_chest)].position;
  for (int side = 0; side < 2; ++side) {
    const Side which = static_cast<Side>(side);
    const float s = side == 0 ? 1.f : -1.f;
    const int shoulder =
        side == 0 ? index_of(Joint::left_shoulder) : index_of(Joint::right_shoulder);
    const bool tracked = (frame.valid_mask & (side == 0 ? kLeftValid : kRightValid)) != 0;
    const Pose& controller = side == 0 ? frame.left : frame.right;
    w[shoulder] = {upper_chest_ws + upper_rot * rest[shoulder], upper_rot};
    const glm::vec3 upper_arm_ws = w[shoulder].position + upper_rot * rest[shoulder + 1];
    glm::vec3 wrist_target;
    glm::quat hand_rot;
    if (tracked) {
      wrist_target = frame.wrist_ws[side];
      hand_rot = controller.orientation_ws * hand_from_grip(which);
    } else {
      // Untracked: the arm hangs relaxed at the side.
      wrist_target =
          upper_arm_ws +
          upper_rot * glm::vec3(0.f, -kHangingArmReachShare * (body.upper_arm_m + body.forearm_m),
                                kHangingArmForwardShare * body.stature_m);
      hand_rot = upper_rot * glm::quat(kHalfSqrt2, 0.f, 0.f, -kHalfSqrt2 * s);
    }
    const glm::vec3 rest_axis{s, 0.f, 0.f};
    const RestFrame arm_frame = side == 0 ? RestFrame::left_arm : RestFrame::right_arm;
    glm::vec3 pole =
        twisted ? chest_left_ws * (kElbowPoleOut * s) - kUp * kElbowPoleDown -
                      chest_forward_ws * kElbowPoleBack
                : body_rot * glm::vec3(kElbowPoleOut * s, -kElbowPoleDown, -kElbowPoleBack);
    if (tracked && p.elbow_from_controller > 0.f) {
      // [embody] The grip's +Z runs back along the forearm: the elbow is about a forearm behind
      // the wrist, which says which way the arm bends better than any fixed pole (a fixed pole
      // nearly along a hanging arm flips the elbow from one tick to the next).
      const glm::quat& q = controller.orientation_ws;  // its +Z axis: R's third column
      const glm::vec3 grip_z{2.f * (q.x * q.z + q.w * q.y), 2.f * (q.y * q.z - q.w * q.x),
                             1.f - 2.f * (q.x * q.x + q.y * q.y)};
      const glm::vec3 elbow_guess = wrist_target + grip_z * body.forearm_m;
      // Not normalised: only the part of a pole across the shoulder-wrist line counts, and the
      // guess's part is the guessed elbow's distance from that line, so an arm the guess says is
      // straight leaves the bend to the fixed pole instead of to noise.
      pole = pole * (kElbowPoleInverseLength * (1.f - p.elbow_from_controller) * body.upper_arm_m) +
             (elbow_guess - upper_arm_ws) * p.elbow_from_controller;
      // Low-passed: a wrist's twist moves the guess faster than an elbow moves.
      glm::vec3& smoothed = elbow_pole_ws_[side];
      smoothed = first_tick || glm::dot(smoothed, smoothed) < 1e-8f
                     ? pole
                     : smoothed + (pole - smoothed) * (dt_s / (p.elbow_pole_tau_s + dt_s));
      pole = smoothed;
    }
    const TwoBoneIkResult ik = solve_two_bone_ik(upper_arm_ws, wrist_target, body.upper_arm_m,
                                                 body.forearm_m, pole, upper_rot * rest_axis);
    if (!ik.reached) {
      unreachable |= side == 0 ? kIkLeftArm : kIkRightArm;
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
    const glm::quat foot_rot = heading_rotation(targets.foot_heading_ws[side]);
    const glm::vec3 hip_ws = hips_ws + body_rot * rest[upper_leg];
    glm::vec3 ankle_target = targets.sole_ws[side] + kUp * body.ankle_above_sole_m[side];
    glm::vec3 pole = foot_rot * glm::vec3(0.f, 0.f, 1.f) + body_rot * glm::vec3(0.f, 0.f, 1.f);
    if (targets.knee_ws != nullptr) {
      // [match] The knee bends towards the captured knee (the fixed pole only breaks a tie).
      pole = (*targets.knee_ws)[side] - 0.5f * (hip_ws + ankle_target) + pole * kMatchKneeTieBreak;
    }
    if (p.leg_ik_softness_m > 0.f) {
      // [embody] Soft IK: near full extension the knee keeps a little bend instead of popping.
      const glm::vec3 reach = ankle_target - hip_ws;
      const float distance = glm::length(reach);
      const float soft = soft_reach_m(distance, body.thigh_m + body.shank_m, p.leg_ik_softness_m);
      if (soft < distance) {
        ankle_target = hip_ws + reach * (soft / distance);
      }
    }
    const TwoBoneIkResult ik =
        solve_two_bone_ik(hip_ws, ankle_target, body.thigh_m, body.shank_m, pole, -kUp);
    if (!ik.reached) {
      unreachable |= side == 0 ? kIkLeftLeg : kIkRightLeg;
    }
    const glm::vec3 thigh_dir = safe_normalize(ik.mid_ws - hip_ws, -kUp);
    const glm::vec3 shank_dir = safe_normalize(ik.end_ws - ik.mid_ws, thigh_dir);
    const glm::vec3 bend =
        (ik.mid_ws - hip_ws) - (ik.end_ws - hip_ws) * 0.5f + pole * kStraightLegPoleShare;
    w[upper_leg] = {hip_ws, rotation_from_axes(RestFrame::leg, thigh_dir, bend)};
    w[upper_leg + 1] = {ik.mid_ws, rotation_from_axes(RestFrame::leg, shank_dir, bend)};
    w[upper_leg + 2] = {ik.end_ws, foot_rot};
    w[upper_leg + 3] = {ik.end_ws + foot_rot * rest[upper_leg + 3], foot_rot};
  }
  return unreachable;
}

}  // namespace embody::core
