// Conversions between proto's wire structs and core's solver types (quaternions are x,y,z,w on the
// wire and glm::quat(w, x, y, z) in core: read by name, never memcpy; docs/conventions.md).
#pragma once

#include "embody/core/body_profile.h"
#include "embody/core/body_solver.h"
#include "embody/core/tracking_input.h"
#include "embody/proto/messages.h"

namespace embody::server {

inline core::Pose to_core(const proto::DevicePose& p) {
  core::Pose out;
  out.position_ws = glm::vec3(p.position_ws.x, p.position_ws.y, p.position_ws.z);
  out.orientation_ws =
      glm::quat(p.orientation_ws.w, p.orientation_ws.x, p.orientation_ws.y, p.orientation_ws.z);
  return out;
}

inline core::TrackingInput to_tracking_input(const proto::PoseMessage& pose) {
  core::TrackingInput in;
  in.time_s = pose.client_time_s;
  in.valid_mask = pose.valid_mask;
  in.hmd = to_core(pose.devices[0]);
  in.left_controller = to_core(pose.devices[1]);
  in.right_controller = to_core(pose.devices[2]);
  return in;
}

inline proto::Vec3 to_proto(const glm::vec3& v) {
  return {v.x, v.y, v.z};
}
inline proto::Quat to_proto(const glm::quat& q) {
  return {q.x, q.y, q.z, q.w};
}

// The solver's and the wire's sexes share their values, so a cast in a log or a recording reads
// the same either way.
static_assert(static_cast<int>(core::Sex::female) == static_cast<int>(proto::Sex::kFemale) &&
              static_cast<int>(core::Sex::male) == static_cast<int>(proto::Sex::kMale));
inline core::Sex to_core(proto::Sex s) {
  return s == proto::Sex::kMale ? core::Sex::male : core::Sex::female;
}

inline proto::FootState to_proto(core::FootState s) {
  switch (s) {
    case core::FootState::planted:
      return proto::FootState::kPlanted;
    case core::FootState::stepping:
      return proto::FootState::kStepping;
    case core::FootState::resetting:
      return proto::FootState::kResetting;
  }
  return proto::FootState::kPlanted;
}

}  // namespace embody::server
