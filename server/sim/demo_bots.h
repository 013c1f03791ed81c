// --demo N: in-process bots that replay bundled mocap clips through the normal input path
// (encode the binary pose, decode and validate it with PoseGuard, post it to the avatar's slot),
// so a viewer shows bodies walking with no headset.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sim/bvh.h"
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
  std::vector<TrackedClip> clips_;
  std::vector<Bot> bots_;
};

}  // namespace embody::server
