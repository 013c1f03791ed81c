// RoomFanout groups a room's members by MemberSink::lane(): one post per network thread that has
// members, queuing on them in room order; members without a known lane get send_frame at once.
#include "net/room_fanout.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace embody::server {
namespace {

struct Delivery {
  std::string sink;
  bool on_lane;  // send_frame_on_lane (true) or send_frame (false)
};

class LaneSink : public MemberSink {
 public:
  LaneSink(std::string name, std::size_t lane, std::vector<Delivery>& log)
      : name_(std::move(name)), lane_(lane), log_(log) {}
  void send_frame(const SharedBytes&) override { log_.push_back({name_, false}); }
  void send_control(const SharedText&) override {}
  std::size_t lane() const override { return lane_; }
  void send_frame_on_lane(const SharedBytes&) override { log_.push_back({name_, true}); }

 private:
  std::string name_;
  std::size_t lane_;
  std::vector<Delivery>& log_;
};

TEST(RoomFanout, OnePostPerLaneWithMembersQueuedInRoomOrder) {
  net::io_context lane0;
  net::io_context lane1;
  RoomFanout fanout({&lane0, &lane1});
  std::vector<Delivery> log;
  auto room = std::make_shared<RoomFrame>();
  room->frame = std::make_shared<const std::vector<std::uint8_t>>(8, 0);
  room->members = {std::make_shared<LaneSink>("a0", 0, log),
                   std::make_shared<LaneSink>("b1", 1, log),
                   std::make_shared<LaneSink>("c0", 0, log),
                   std::make_shared<LaneSink>("none", MemberSink::kNoLane, log),
                   std::make_shared<LaneSink>("unknown", 5, log)};
  fanout.deliver(room);
  // Members without a lane this fan-out knows were served during deliver, through send_frame.
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[0].sink, "none");
  EXPECT_EQ(log[1].sink, "unknown");
  EXPECT_FALSE(log[0].on_lane);
  EXPECT_FALSE(log[1].on_lane);

  log.clear();
  EXPECT_EQ(lane0.poll(), 1u) << "one handler for both lane-0 members";
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[0].sink, "a0");
  EXPECT_EQ(log[1].sink, "c0");
  EXPECT_TRUE(log[0].on_lane && log[1].on_lane);

  log.clear();
  EXPECT_EQ(lane1.poll(), 1u);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].sink, "b1");
  EXPECT_TRUE(log[0].on_lane);
}

TEST(RoomFanout, SinksWithoutALaneNeverGetSendFrameOnLane) {
  net::io_context lane0;
  RoomFanout fanout({&lane0});
  std::vector<Delivery> log;
  auto room = std::make_shared<RoomFrame>();
  room->frame = std::make_shared<const std::vector<std::uint8_t>>(8, 0);
  room->members = {std::make_shared<LaneSink>("none", MemberSink::kNoLane, log)};
  fanout.deliver(room);
  EXPECT_EQ(lane0.poll(), 0u) << "no post for a room without lane members";
  ASSERT_EQ(log.size(), 1u);
  EXPECT_FALSE(log[0].on_lane);
}

}  // namespace
}  // namespace embody::server
