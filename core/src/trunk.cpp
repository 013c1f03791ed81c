// The trunk stage: head, neck, the pelvis' lean (crouch and bend, hunch) and its spring-damper.
#include "embody/core/trunk.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace embody::core {
namespace {

const glm::vec3 kUp{0.f, 1.f, 0.f};
// Rotation of π about +Y: the HMD looks down -Z, the avatar's head down +Z (docs/conventions.md).
const glm::quat kYawPi{0.f, 0.f, 1.f, 0.f};

}  // namespace

void Trunk::reset(const glm::vec3& hips_ws) {
  *this = Trunk{};
  hips_ws_ = hips_ws;
}

TrunkPose Trunk::place(const SolverParams& p, const TrunkBody& body, float dt_s,
                       const TrackedFrame& frame, const glm::quat& hips_rot, bool first_tick) {
  const auto rest = [&](Joint j) { return body.rest_offsets_ls[index_of(j)]; };
  const Pose& hmd = frame.hmd;
  TrunkPose pose;
  pose.hips_rot = hips_rot;
  pose.head_rot = hmd.orientation_ws * kYawPi;
  pose.head_ws = hmd.position_ws - pose.head_rot * body.eye_offset_head_ls;
  // Neck half-way between the body's heading and the head (normalised lerp on the short arc).
  const glm::quat head_near =
      glm::dot(hips_rot, pose.head_rot) < 0.f ? -pose.head_rot : pose.head_rot;
  pose.neck_rot = glm::normalize(hips_rot + head_near);
  pose.neck_ws = pose.head_ws - pose.neck_rot * rest(Joint::head);
  const float trunk_m = rest(Joint::spine).y + rest(Joint::chest).y + rest(Joint::upper_chest).y +
                        rest(Joint::neck).y;
  pose.trunk_m = trunk_m;
  glm::vec3 lean{0.f};
  const glm::vec3 body_forward = hips_rot * glm::vec3(0.f, 0.f, 1.f);
  float lean_cap_share = kTrunkMaxLeanShare;
  if (p.crouch_pelvis_share > 0.f) {
    // [embody] Crouch and bend: beyond a dead zone (head bob, nodding), the pelvis follows the
    // head down by a share of its drop (the knees bend) and the trunk flexes at the hips for the
    // rest, which puts the pelvis behind the head.
    const float drop =
        std::max(0.f, body.standing_eye_height_m - (hmd.position_ws.y - body.ground_y_m) -
                          p.crouch_dead_zone_m);
    float pelvis_drop = p.crouch_pelvis_share * drop;
    if (p.crouch_pelvis_max_drop_share > 0.f) {
      // [embody] The knees fold only so far: the pelvis' share saturates, the hinge takes the rest.
      const float max_drop = p.crouch_pelvis_max_drop_share * rest(Joint::hips).y;
      // x m / (m + x): slope 1 at the top, never past m; no libm (the tick stays bit-exact).
      pelvis_drop = pelvis_drop * max_drop / (max_drop + pelvis_drop);
    }
    const float vertical =
        std::max(trunk_m - (drop - pelvis_drop), kTrunkMinVerticalShare * trunk_m);
    const float crouch_lean_m = std::sqrt(trunk_m * trunk_m - vertical * vertical);
    lean -= body_forward * crouch_lean_m;
    // [embody] Reaching far down the trunk bends over further than any other lean may take it.
    lean_cap_share =
        std::max(lean_cap_share, std::min(crouch_lean_m / trunk_m, p.crouch_max_lean_share));
  }
  if (p.hunch_from_hands_gain > 0.f) {
    // [embody] Hunch: hands hanging behind the eyes mean the trunk leans forward. Only hands below
    // the shoulders (half the neck-to-head offset below the neck) count.
    const float shoulder_y = pose.neck_ws.y - 0.5f * rest(Joint::head).y;
    float sum = 0.f;
    int count = 0;
    for (int side = 0; side < 2; ++side) {
      if ((frame.valid_mask & (side == 0 ? kLeftValid : kRightValid)) == 0) {
        continue;
      }
      const glm::vec3& wrist = frame.wrist_ws[side];
      if (wrist.y < shoulder_y) {
        const glm::vec3 to_eyes = hmd.position_ws - wrist;
        sum += glm::dot(glm::vec3(to_eyes.x, 0.f, to_eyes.z), body_forward);
        ++count;
      }
    }
    const float excess =
        count > 0 ? std::max(0.f, sum / float(count) - body.eye_offset_head_ls.z) : 0.f;
    const float hunch_target = p.hunch_from_hands_gain * excess;
    hunch_m_ = first_tick && p.settle_on_first_tick
                   ? hunch_target
                   : hunch_m_ + (hunch_target - hunch_m_) * (dt_s / (p.hunch_filter_tau_s + dt_s));
    lean -= body_forward * hunch_m_;
  }
  const float lean_m = glm::length(lean);
  if (lean_m > lean_cap_share * trunk_m) {
    lean *= lean_cap_share * trunk_m / lean_m;
  }
  pose.hips_target_ws = pose.neck_ws + lean -
                        kUp * std::sqrt(std::max(trunk_m * trunk_m - glm::dot(lean, lean), 0.f));
  return pose;
}

void Trunk::follow(const SolverParams& p, float dt_s, const glm::vec3& hips_target,
                   bool first_tick) {
  if (first_tick) {
    hips_ws_ = hips_target;
    hips_velocity_ws_ = glm::vec3(0.f);
  } else {
    // Implicit Euler of x'' = k (target - x) - c (x' - f target'): unconditionally stable for
    // any dt. f = 0 is the paper's spring; f > 0 [embody] removes the lag behind a moving target.
    const float k = p.trunk_stiffness;
    const float c = p.trunk_damping;
    glm::vec3 target_velocity =
        (p.trunk_velocity_feedforward / dt_s) * (hips_target - prev_hips_target_ws_);
    target_velocity.y *= p.trunk_feedforward_vertical_share;
    hips_velocity_ws_ =
        (hips_velocity_ws_ + (dt_s * k) * (hips_target - hips_ws_) + (dt_s * c) * target_velocity) /
        (1.f + dt_s * c + dt_s * dt_s * k);
    hips_ws_ += dt_s * hips_velocity_ws_;
    const glm::vec3 lag = hips_ws_ - hips_target;
    const float lag_m = glm::length(lag);
    if (lag_m > p.trunk_max_lag_m) {
      hips_ws_ = hips_target + lag * (p.trunk_max_lag_m / lag_m);
    }
  }
  prev_hips_target_ws_ = hips_target;
}

void Trunk::set_hips(const glm::vec3& hips_ws, const glm::vec3& hips_target_ws) {
  hips_ws_ = hips_ws;
  hips_velocity_ws_ = glm::vec3(0.f);
  prev_hips_target_ws_ = hips_target_ws;
}

}  // namespace embody::core
