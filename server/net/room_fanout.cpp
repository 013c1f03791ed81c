#include "net/room_fanout.h"

#include <boost/asio/post.hpp>

#include <algorithm>
#include <array>
#include <cstdint>

#include "embody/proto/wire.h"

namespace embody::server {

void RoomFanout::deliver(std::shared_ptr<const RoomFrame> room) {
  // Which network thread owns each member (at most 8 threads, config.cpp, so a byte and a bit
  // each; at most kMaxAvatarsPerFrame members).
  constexpr std::uint8_t kNoThread = 0xFF;
  std::array<std::uint8_t, proto::kMaxAvatarsPerFrame> lane{};
  unsigned threads = 0;
  const std::size_t n = std::min(room->members.size(), lane.size());
  for (std::size_t i = 0; i < n; ++i) {
    MemberSink& member = *room->members[i];
    const std::size_t t = member.lane();
    if (t < lanes_.size()) {
      lane[i] = static_cast<std::uint8_t>(t);
      threads |= 1u << t;
    } else {
      lane[i] = kNoThread;
      member.send_frame(room->frame);
    }
  }
  for (std::size_t t = 0; threads != 0; ++t, threads >>= 1) {
    if ((threads & 1u) == 0)
      continue;
    net::post(*lanes_[t], [room, t, lane, n] {
      for (std::size_t i = 0; i < n; ++i) {
        if (lane[i] == t)
          room->members[i]->send_frame_on_lane(room->frame);
      }
    });
  }
}

}  // namespace embody::server
