// --demo N: in-process bots that replay bundled mocap clips through the normal input path
// (encode the binary pose, decode and validate it with PoseGuard, post it to the avatar's slot),
// so a viewer shows bodies walking with no headset. The clips are read by the mocap reader that
// embody-eval and embody-replay use (embody_mocap, core/mocap: BVH, units, floor, headset and
// controller poses).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "sim/hub.h"
#include "sim/pose_guard.h"

namespace embody::server {

class DemoBots {
 public:
  DemoBots(Hub& hub, Metrics& metrics) : hub_(hub), metrics_(metrics) {}
  /// Loads every *.bvh in `mocap_dir` and joins `count` bots to `room`. False if no clip loads.
  bool start(int count, const std::string& room, const std::string& mocap_dir, std::string& error);
  /// Called by the hub at the start of each tick (Hub::set_pre_tick).
  void on_tick(std::uint64_t tick, double time_s);
  void stop();

  // One clip as the three devices' poses at kClipHz (HMD, left and right controller grips), moved
  // so that the HMD's mean ground point is at the origin; floor at y = 0.
  struct Clip {
    std::vector<std::array<glm::vec3, 3>> position_ws;
    std::vector<std::array<glm::quat, 3>> orientation_ws;
  };
  static constexpr double kClipHz = 60.0;
  /// False with `error` naming the file and the problem when the clip cannot be used.
  static bool load_clip(const std::string& path, Clip& out, std::string& error);

 private:
  struct Bot {
    std::shared_ptr<AvatarSlot> slot;
    PoseGuard guard;
    std::size_t clip = 0;
    double phase_s = 0.0;
    float offset_x = 0.f, offset_z = 0.f;
    std::uint32_t seq = 0;
  };
  Hub& hub_;
  Metrics& metrics_;
  std::vector<Clip> clips_;
  std::vector<Bot> bots_;
};

}  // namespace embody::server
