// Shared helpers of the hid-bridge tests.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "embody/hid_bridge/pose_sink.h"
#include "embody/hid_bridge/profile.h"
#include "embody_test_matchers.h"

namespace embody::hid_bridge::test {

inline std::string profile_path(const std::string& file) {
  return std::string(EMBODY_HID_PROFILES_DIR) + "/" + file;
}
inline std::string data_path(const std::string& file) {
  return std::string(EMBODY_HID_TEST_DATA_DIR) + "/" + file;
}

inline glm::quat yaw_deg(float deg) {
  return glm::angleAxis(glm::radians(deg), glm::vec3(0.f, 1.f, 0.f));
}

// The pose make_recordings.py writes (protocol axes).
inline const glm::vec3 kHmdPosition{0.10f, 1.638f, -0.20f};
inline const glm::quat kHmdOrientation = yaw_deg(30.f);
inline const glm::vec3 kLeftPosition{-0.25f, 1.05f, -0.35f};
inline const glm::quat kLeftOrientation = yaw_deg(10.f);
inline const glm::vec3 kRightPosition{0.30f, 1.10f, -0.30f};
inline const glm::quat kRightOrientation = yaw_deg(-10.f);

inline glm::vec3 to_glm(const proto::Vec3& v) {
  return {v.x, v.y, v.z};
}
inline glm::quat to_glm(const proto::Quat& q) {
  return glm::quat(q.w, q.x, q.y, q.z);
}

class CapturingSink final : public PoseSink {
 public:
  void send_pose(const proto::PoseMessage& pose) noexcept override { poses.push_back(pose); }
  std::vector<proto::PoseMessage> poses;
};

}  // namespace embody::hid_bridge::test
