// Where the bridge's poses go. The real sink is the C++ client library's connection
// (client_sink.h); tests and --dry-run use their own. Called from the bridge's thread only.
#pragma once

#include "embody/proto/messages.h"

namespace embody::hid_bridge {

class PoseSink {
 public:
  virtual ~PoseSink() = default;
  // One sample of the three points in world space; never throws (hot path).
  virtual void send_pose(const proto::PoseMessage& pose) noexcept = 0;
};

}  // namespace embody::hid_bridge
