#include "sim/pose_guard.h"

#include <algorithm>
#include <cmath>

#include "embody/core/tracking_input.h"
#include "embody/proto/binary.h"
#include "sim/convert.h"

namespace embody::server {

std::string_view reject_reason(proto::DecodeError error) {
  // proto's to_string names are stable (the golden vectors use them).
  return proto::to_string(error);
}

PoseGuard::PoseGuard(const PoseGuardLimits& limits)
    : limits_(limits),
      rate_(RateBudgetLimits{limits.rate_hz, limits.burst, limits.rate_close_factor}) {}

PoseCheck PoseGuard::reject(std::string_view reason) {
  ++consecutive_invalid_;
  PoseCheck check;
  check.reason = reason;
  check.verdict = consecutive_invalid_ >= limits_.max_consecutive_invalid
                      ? PoseVerdict::kCloseInvalid
                      : PoseVerdict::kRejected;
  return check;
}

PoseCheck PoseGuard::reject_decode(proto::DecodeError error) {
  return reject(reject_reason(error));
}

PoseCheck PoseGuard::check_binary(std::span<const std::uint8_t> bytes, double now_s,
                                  proto::PoseMessage& out) {
  const proto::DecodeError error = proto::decode_pose_binary(bytes, out);
  if (error != proto::DecodeError::kNone)
    return reject_decode(error);
  return check_decoded(out, now_s);
}

PoseCheck PoseGuard::check_decoded(const proto::PoseMessage& pose, double now_s) {
  // The solver's own checks (e.g. the HMD height range) so step() never refuses what we accepted.
  const core::TrackingInput input = to_tracking_input(pose);
  if (const core::InputError e = core::validate(input); e != core::InputError::ok) {
    return reject(core::to_string(e));
  }
  // Stale or repeated sequence numbers (protocol.md §6): the stream is ordered, seq only grows.
  if (have_last_ && pose.seq <= last_.seq)
    return reject("stale_seq");
  // Impossible jumps: a device may move at most max_speed × time since the last accepted pose
  // (plus a slack for noise). A real teleport is accepted once enough time has passed.
  if (have_last_) {
    const double dt = std::max(now_s - last_accept_s_, 1e-3);
    const double allowed = limits_.jump_slack_m + limits_.max_speed_mps * dt;
    for (std::size_t d = 0; d < proto::kDeviceCount; ++d) {
      const auto device = static_cast<proto::Device>(d);
      if (!pose.is_valid(device) || !last_.is_valid(device))
        continue;
      const auto& a = pose.devices[d].position_ws;
      const auto& b = last_.devices[d].position_ws;
      const double dx = double(a.x) - b.x, dy = double(a.y) - b.y, dz = double(a.z) - b.z;
      if (dx * dx + dy * dy + dz * dz > allowed * allowed)
        return reject("jump");
    }
  }
  consecutive_invalid_ = 0;
  have_last_ = true;
  last_accept_s_ = now_s;
  last_ = pose;
  return {PoseVerdict::kAccepted, {}};
}

}  // namespace embody::server
