// A minimal BVH reader for the demo bots: parses the hierarchy and motion, and gives the world
// poses of the head and both wrists per frame (what an HMD and two controllers would report).
// Start-up code: allocates freely, reports errors as strings.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

namespace embody::server {

struct TrackedSample {
  // Indexed hmd, left controller, right controller. World space of the clip, metres, +Y up.
  std::array<glm::vec3, 3> position_ws{};
  std::array<glm::quat, 3> orientation_ws{};
};

struct TrackedClip {
  std::string name;
  double frame_time_s = 1.0 / 60.0;
  std::vector<TrackedSample> samples;
};

/// Loads `path` and extracts the three tracked points. Units (cm or m) are detected from the
/// standing height; the floor is moved to y = 0; the clip is centred on its mean root position;
/// frame 0 is dropped (a T-pose in the cc_* clips). Returns false with `error` set on failure.
bool load_tracked_clip(const std::string& path, TrackedClip& out, std::string& error);

}  // namespace embody::server
