// The hub's frame hand-off to the network threads: one post per (room, network thread with
// members of the room), whose handler queues the room's one frame buffer on each of that
// thread's members in room order (MemberSink::send_frame_on_lane). Members are grouped by
// MemberSink::lane(), the index of the network thread that owns them.
#pragma once

#include <memory>
#include <vector>

#include "net/asio_types.h"
#include "sim/hub.h"

namespace embody::server {

class RoomFanout final : public FrameFanout {
 public:
  /// `lanes[i]` is the io_context of network thread i (at most 8, config.cpp); they must outlive
  /// this.
  explicit RoomFanout(std::vector<net::io_context*> lanes) : lanes_(std::move(lanes)) {}

  /// Tick thread or solve worker: posts and returns. A member without a lane, or with one this
  /// fan-out does not know, gets its frame through MemberSink::send_frame.
  void deliver(std::shared_ptr<const RoomFrame> room) override;

 private:
  std::vector<net::io_context*> lanes_;
};

}  // namespace embody::server
