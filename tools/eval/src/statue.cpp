#include "embody/eval/statue.h"

#include <algorithm>
#include <cmath>

namespace embody::eval {

double hmd_heading_rad(const glm::dquat& hmd_rotation, double previous) {
  const glm::dvec3 forward = hmd_rotation * glm::dvec3(0.0, 0.0, -1.0);
  // Below ~6 degrees from vertical the horizontal part is mostly noise.
  if (forward.x * forward.x + forward.z * forward.z < 0.01) {
    return previous;
  }
  // Turning -Z by angle a about +Y gives (-sin a, 0, -cos a).
  return std::atan2(-forward.x, -forward.z);
}

std::vector<JointPositions> statue_capture(const Capture& capture) {
  std::vector<JointPositions> statue;
  if (capture.joints.empty() || capture.tracking.empty()) {
    return statue;
  }
  const JointPositions& first = capture.joints.front();
  const glm::dvec3 hmd0 = capture.tracking.front().hmd.position;
  const double heading0 = hmd_heading_rad(capture.tracking.front().hmd.rotation, 0.0);
  const std::size_t n = std::min(capture.joints.size(), capture.tracking.size());
  statue.reserve(n);
  double heading = heading0;
  for (std::size_t t = 0; t < n; ++t) {
    const DevicePose& hmd = capture.tracking[t].hmd;
    heading = hmd_heading_rad(hmd.rotation, heading);
    const glm::dquat turn = glm::angleAxis(heading - heading0, glm::dvec3(0.0, 1.0, 0.0));
    JointPositions p;
    for (std::size_t j = 0; j < kJointCount; ++j) {
      p[j] = hmd.position + turn * (first[j] - hmd0);
      if (is_lower_body(j)) {
        p[j].y = first[j].y;
      }
    }
    statue.push_back(p);
  }
  return statue;
}

}  // namespace embody::eval
