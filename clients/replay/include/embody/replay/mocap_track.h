// Pose sources from motion capture, for embody-replay and embody-loadgen: the head and wrist
// tracks that embody_mocap derives from a BVH clip (core/mocap, capture.h), turned into
// protocol poses at any time t (the HMD between the eyes, each controller's grip behind its wrist).
//
// A clip is re-centred so that its first HMD position is at x = z = 0; a track then places it at
// its own offset (the bots' spread). Looping plays the clip forward, then backward (ping-pong), so
// the motion never jumps at the loop point: the server rejects impossible jumps.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "embody/proto/messages.h"

namespace embody::replay {

// Where a controller's grip is behind the wrist it is held in: the server's solver puts the wrist
// this far along the controller's +Z from the grip (SolverParams::grip_to_wrist_m, whose default
// this is; clients know the protocol, not the solver: docs/conventions.md).
inline constexpr double kGripToWristM = 0.07;

// One clip's device poses sampled at a fixed rate, metres, world space (docs/conventions.md).
struct MocapClip {
  std::string name;  // file stem
  double sample_hz = 120.0;
  std::vector<proto::PoseMessage> samples;  // devices and valid_mask only; seq and time unset
  double duration_s() const;
};

// Loads BVH files through embody_mocap (load_capture) and re-centres them. Start-up code:
// throws std::runtime_error naming the file when one does not load.
std::vector<std::shared_ptr<const MocapClip>> load_clips(const std::vector<std::string>& paths,
                                                         double sample_hz = 120.0);
// Every *.bvh file in `dir`, sorted by name.
std::vector<std::string> list_bvh_files(const std::string& dir);

struct TrackOptions {
  double start_offset_s = 0.0;  // clip time at t = 0
  double speed = 1.0;           // clip seconds per second, > 0
  bool loop = true;             // ping-pong; false: the track ends with the clip
  proto::Vec3 offset_ws;        // added to every position (y usually 0)
};

class MocapTrack {
 public:
  MocapTrack(std::shared_ptr<const MocapClip> clip, const TrackOptions& options);
  // The pose at time t_s since the track started (positions interpolated linearly, rotations by
  // slerp). seq and client_time_s are left 0 for the sender.
  proto::PoseMessage sample(double t_s) const;
  // False once a non-looping track has played its clip.
  bool active(double t_s) const;
  const MocapClip& clip() const { return *clip_; }

 private:
  std::shared_ptr<const MocapClip> clip_;
  TrackOptions options_;
};

// Position of user `index` of `count` on a square grid `spacing_m` apart, centred on the origin.
proto::Vec3 grid_offset(std::size_t index, std::size_t count, double spacing_m);

}  // namespace embody::replay
