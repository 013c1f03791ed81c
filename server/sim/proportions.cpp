#include "sim/proportions.h"

namespace embody::server {

core::HumanoidProportions to_solver_proportions(const proto::Proportions& p,
                                                float eye_height_ratio) {
  const float k = eye_height_ratio / p.eye_height;
  core::HumanoidProportions out;
  out.eye_height = eye_height_ratio;
  out.chin_height = p.chin_height * k;
  out.neck_height = p.neck_height * k;
  out.shoulder_height = p.shoulder_height * k;
  out.hip_height = p.hip_height * k;
  out.knee_height = p.knee_height * k;
  out.ankle_height = p.ankle_height * k;
  out.shoulder_width = p.shoulder_width * k;
  out.hip_width = p.hip_width * k;
  out.upper_arm_length = p.upper_arm_length * k;
  out.forearm_length = p.forearm_length * k;
  out.hand_length = p.hand_length * k;
  out.foot_length = p.foot_length * k;
  out.eye_forward = p.eye_forward * k;
  out.upper_trunk_share = p.upper_trunk_share;
  out.middle_trunk_share = p.middle_trunk_share;
  out.leg_slack = 0.f;
  return out;
}

}  // namespace embody::server
