// The simulation without a network: ticks driven by hand, sinks recording what they receive.
#include "sim/hub.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <mutex>
#include <set>

#include "embody/proto/binary.h"
#include "embody/proto/text.h"
#include "sim/recording.h"

namespace embody::server {
namespace {

struct RecordingSink : MemberSink {
  std::vector<SharedBytes> frames;
  std::vector<std::string> controls;
  void send_frame(const SharedBytes& f) override { frames.push_back(f); }
  void send_control(const SharedText& t) override { controls.push_back(*t); }
};

proto::PoseMessage standing(std::uint32_t seq, float x) {
  proto::PoseMessage p;
  p.seq = seq;
  p.client_time_s = seq / 60.0;
  p.valid_mask = 0b111;
  p.devices[0].position_ws = {x, 1.65f, -0.002f * static_cast<float>(seq)};
  p.devices[1].position_ws = {x - 0.25f, 1.0f, -0.15f};
  p.devices[2].position_ws = {x + 0.25f, 1.0f, -0.15f};
  return p;
}

TEST(Hub, WelcomeThenFramesCarryingTheLastSequenceApplied) {
  Metrics metrics;
  HubOptions options;
  options.solve_threads = 1;
  Hub hub(options, metrics);
  auto sink = std::make_shared<RecordingSink>();
  std::shared_ptr<AvatarSlot> slot;
  ASSERT_EQ(hub.join({"r", "me", {}}, sink, slot), JoinError::kNone);
  hub.run_tick(0);
  ASSERT_EQ(sink->controls.size(), 1u);
  proto::ServerMessage msg;
  ASSERT_EQ(proto::decode_server_text(sink->controls[0], msg), proto::DecodeError::kNone);
  ASSERT_TRUE(std::holds_alternative<proto::WelcomeMessage>(msg));
  EXPECT_EQ(std::get<proto::WelcomeMessage>(msg).avatar_id, slot->avatar_id());
  slot->post(standing(41, 0.f));
  hub.run_tick(1);
  slot->post(standing(42, 0.f));
  hub.run_tick(2);
  proto::Frame frame;
  ASSERT_EQ(proto::decode_frame(*sink->frames.back(), frame), proto::DecodeError::kNone);
  EXPECT_EQ(frame.header.tick, 2u);
  ASSERT_EQ(frame.avatars.size(), 1u);
  EXPECT_EQ(frame.avatars[0].last_seq, 42u);
}

// The join's display-only avatar travels like the display name: in the newcomer's welcome, in
// the avatar_joined the others get, and in later avatar entries; an avatar without one has none.
TEST(Hub, RelaysTheAvatarModelAJoinNamedToEveryone) {
  Metrics metrics;
  HubOptions options;
  options.solve_threads = 1;
  Hub hub(options, metrics);
  auto first = std::make_shared<RecordingSink>();
  auto second = std::make_shared<RecordingSink>();
  std::shared_ptr<AvatarSlot> s1, s2;
  ASSERT_EQ(hub.join({"r", "plain", {}}, first, s1), JoinError::kNone);
  hub.run_tick(0);
  ASSERT_EQ(hub.join({"r", "shown", {}, "https://models.example/a.vrm"}, second, s2),
            JoinError::kNone);
  hub.run_tick(1);
  auto avatar_of = [](const std::vector<proto::AvatarInfo>& all, std::uint16_t id) {
    for (const auto& a : all)
      if (a.id == id)
        return a.avatar;
    ADD_FAILURE() << "no avatar " << id;
    return std::optional<std::string>{};
  };
  proto::ServerMessage msg;
  ASSERT_EQ(proto::decode_server_text(second->controls.at(0), msg), proto::DecodeError::kNone);
  const auto& welcome = std::get<proto::WelcomeMessage>(msg);
  EXPECT_EQ(avatar_of(welcome.avatars, s2->avatar_id()), "https://models.example/a.vrm");
  EXPECT_EQ(avatar_of(welcome.avatars, s1->avatar_id()), std::nullopt);
  ASSERT_EQ(first->controls.size(), 2u);  // its welcome, then the newcomer
  ASSERT_EQ(proto::decode_server_text(first->controls[1], msg), proto::DecodeError::kNone);
  ASSERT_TRUE(std::holds_alternative<proto::AvatarJoinedMessage>(msg));
  EXPECT_EQ(std::get<proto::AvatarJoinedMessage>(msg).avatar.avatar,
            "https://models.example/a.vrm");
}

// A calibrate with proportions rebuilds the avatar for that humanoid: the next avatar_updated's
// skeleton has its upper arm at the given fraction of the stature the HMD implies (rescaled so the
// eyes are at the solver's eye ratio), and later calibrates without proportions keep them.
TEST(Hub, CalibrateWithProportionsFitsTheSkeletonToThem) {
  Metrics metrics;
  HubOptions options;
  options.solve_threads = 1;
  Hub hub(options, metrics);
  auto sink = std::make_shared<RecordingSink>();
  std::shared_ptr<AvatarSlot> slot;
  ASSERT_EQ(hub.join({"r", "me", {}}, sink, slot), JoinError::kNone);
  std::uint32_t seq = 0;
  auto upper_arm_after_calibrating = [&](const proto::CalibrateMessage& m) {
    hub.calibrate(slot, m);
    slot->post(standing(++seq, 0.f));
    sink->controls.clear();
    hub.run_tick(seq);
    for (const auto& text : sink->controls) {
      proto::ServerMessage msg;
      if (proto::decode_server_text(text, msg) == proto::DecodeError::kNone &&
          std::holds_alternative<proto::AvatarUpdatedMessage>(msg)) {
        const auto& o = std::get<proto::AvatarUpdatedMessage>(msg).avatar.skeleton.rest_offsets_ls;
        return std::hypot(o[8].x, o[8].y, o[8].z);  // leftLowerArm: the upper arm's length
      }
    }
    ADD_FAILURE() << "no avatar_updated";
    return 0.f;
  };
  const float stature = 1.65f / 0.936f;  // the HMD's height / the solver's eye ratio
  const float default_arm = upper_arm_after_calibrating({});
  EXPECT_NEAR(default_arm, 0.186f * stature, 1e-3f);
  proto::CalibrateMessage shaped;
  shaped.proportions = proto::Proportions{0.93f, 0.865f, 0.82f, 0.815f, 0.52f, 0.28f, 0.04f, 0.25f,
                                          0.2f,  0.22f,  0.15f, 0.11f,  0.15f, 0.05f, 0.4f,  0.35f};
  const float long_arm = 0.22f * 0.936f / 0.93f * stature;
  EXPECT_NEAR(upper_arm_after_calibrating(shaped), long_arm, 1e-3f);
  EXPECT_NEAR(upper_arm_after_calibrating({}), long_arm, 1e-3f);
}

TEST(Hub, FrameDebugPutsTheCentresOfMassAndPressureInFrames) {
  for (const bool debug : {false, true}) {
    Metrics metrics;
    HubOptions options;
    options.solve_threads = 1;
    options.frame_debug = debug;
    Hub hub(options, metrics);
    auto sink = std::make_shared<RecordingSink>();
    std::shared_ptr<AvatarSlot> slot;
    ASSERT_EQ(hub.join({"r", "me", {}}, sink, slot), JoinError::kNone);
    for (std::uint32_t seq = 1; seq <= 30; ++seq) {
      slot->post(standing(seq, 0.5f));
      hub.run_tick(seq);
    }
    proto::Frame frame;
    ASSERT_EQ(proto::decode_frame(*sink->frames.back(), frame), proto::DecodeError::kNone);
    ASSERT_EQ(frame.avatars.size(), 1u);
    const auto& state = frame.avatars[0];
    ASSERT_EQ(state.debug.has_value(), debug);
    if (!debug)
      continue;
    // Standing still with the HMD at x = 0.5: the COM is above the feet, the COP on the floor.
    EXPECT_NEAR(state.debug->com_ws.x, 0.5f, 0.1f);
    EXPECT_GT(state.debug->com_ws.y, 0.7f);
    EXPECT_LT(state.debug->com_ws.y, 1.2f);
    EXPECT_NEAR(state.debug->cop_ws.x, 0.5f, 0.1f);
    EXPECT_NEAR(state.debug->cop_ws.y, 0.f, 0.01f);
  }
}

TEST(Hub, EveryMemberOfARoomGetsTheSameFrameBuffer) {
  Metrics metrics;
  HubOptions options;
  options.solve_threads = 1;
  Hub hub(options, metrics);
  auto a = std::make_shared<RecordingSink>();
  auto b = std::make_shared<RecordingSink>();
  std::shared_ptr<AvatarSlot> sa, sb;
  hub.join({"r", "a", {}}, a, sa);
  hub.join({"r", "b", {}}, b, sb);
  sa->post(standing(1, 0.f));
  sb->post(standing(1, 1.f));
  hub.run_tick(0);
  ASSERT_EQ(a->frames.size(), 1u);
  ASSERT_EQ(b->frames.size(), 1u);
  EXPECT_EQ(a->frames[0].get(), b->frames[0].get());  // one encode, one buffer
}

// A fan-out (the network layer's) gets each room's frame once per tick with exactly that room's
// live members, in room order; members' own send_frame is then never called.
struct RecordingFanout : FrameFanout {
  std::mutex mutex;
  std::vector<std::shared_ptr<const RoomFrame>> rooms;
  void deliver(std::shared_ptr<const RoomFrame> room) override {
    std::lock_guard lock(mutex);
    rooms.push_back(std::move(room));
  }
};

TEST(Hub, FanoutGetsOneHandOffPerRoomWithThatRoomsMembersOnly) {
  for (const int threads : {1, 2}) {
    Metrics metrics;
    HubOptions options;
    options.solve_threads = threads;
    options.parallel_min_avatars = 1;  // the workers deliver too
    Hub hub(options, metrics);
    RecordingFanout fanout;
    hub.set_frame_fanout(&fanout);
    std::map<std::string, std::vector<std::shared_ptr<RecordingSink>>> sinks;
    std::map<std::string, std::vector<std::shared_ptr<AvatarSlot>>> slots;
    for (const std::string room : {"a", "b", "c"}) {
      for (int k = 0; k < 3; ++k) {
        auto sink = std::make_shared<RecordingSink>();
        std::shared_ptr<AvatarSlot> slot;
        ASSERT_EQ(hub.join({room, room + std::to_string(k), {}}, sink, slot), JoinError::kNone);
        sinks[room].push_back(sink);
        slots[room].push_back(slot);
      }
    }
    std::shared_ptr<AvatarSlot> bot;  // a member without a sink (a demo bot) is in frames only
    ASSERT_EQ(hub.join({"c", "bot", {}}, {}, bot), JoinError::kNone);
    sinks["b"][1].reset();  // a member whose connection is gone is skipped
    std::uint32_t seq = 0;
    for (std::uint64_t tick = 0; tick < 3; ++tick) {
      ++seq;
      for (auto& [room, list] : slots) {
        for (std::size_t k = 0; k < list.size(); ++k)
          list[k]->post(standing(seq, static_cast<float>(k)));
      }
      bot->post(standing(seq, 5.f));
      fanout.rooms.clear();
      hub.run_tick(tick);
      ASSERT_EQ(fanout.rooms.size(), 3u);  // one per room, not one per member
      std::set<const MemberSink*> seen;
      for (const auto& rf : fanout.rooms) {
        ASSERT_TRUE(rf->frame);
        proto::Frame frame;
        ASSERT_EQ(proto::decode_frame(*rf->frame, frame), proto::DecodeError::kNone);
        // Which room is this? Its members must be exactly that room's live sinks, in order.
        std::string room;
        for (auto& [name, list] : sinks) {
          for (auto& sk : list) {
            if (sk && !rf->members.empty() && rf->members[0].get() == sk.get())
              room = name;
          }
        }
        ASSERT_FALSE(room.empty());
        std::vector<const MemberSink*> want;
        for (auto& sk : sinks[room]) {
          if (sk)
            want.push_back(sk.get());
        }
        std::vector<const MemberSink*> got;
        for (auto& m : rf->members) {
          got.push_back(m.get());
          EXPECT_TRUE(seen.insert(m.get()).second);  // no member in two rooms' hand-offs
        }
        EXPECT_EQ(got, want) << "room " << room;
        std::set<std::uint16_t> ids;
        for (const auto& av : frame.avatars)
          ids.insert(av.avatar_id);
        std::set<std::uint16_t> want_ids;
        for (auto& sl : slots[room])
          want_ids.insert(sl->avatar_id());
        if (room == "c")
          want_ids.insert(bot->avatar_id());
        EXPECT_EQ(ids, want_ids) << "room " << room;
      }
    }
    for (auto& [room, list] : sinks) {
      for (auto& sk : list) {
        if (sk) {
          EXPECT_TRUE(sk->frames.empty());  // frames went through the fan-out only
        }
      }
    }
    hub.set_frame_fanout(nullptr);
  }
}

TEST(Hub, RoomSizeIsACapacity) {
  Metrics metrics;
  HubOptions options;
  options.max_room_size = 2;
  options.solve_threads = 1;
  Hub hub(options, metrics);
  std::shared_ptr<AvatarSlot> s1, s2, s3;
  EXPECT_EQ(hub.join({"r", "1", {}}, {}, s1), JoinError::kNone);
  EXPECT_EQ(hub.join({"r", "2", {}}, {}, s2), JoinError::kNone);
  EXPECT_EQ(hub.join({"r", "3", {}}, {}, s3), JoinError::kRoomFull);
  hub.leave(s1);
  EXPECT_EQ(hub.join({"r", "3", {}}, {}, s3), JoinError::kNone);
  EXPECT_NE(s3->avatar_id(), s1->avatar_id());  // ids are not reused at once
}

TEST(Hub, ParallelSolveGivesTheSameFramesAsOneThread) {
  auto run = [](int threads) {
    Metrics metrics;
    HubOptions options;
    options.solve_threads = threads;
    options.parallel_min_avatars = 1;
    Hub hub(options, metrics);
    std::vector<std::shared_ptr<AvatarSlot>> slots(12);
    std::vector<std::uint64_t> hashes;
    hub.set_frame_observer([&](const std::string&, std::uint64_t, const SharedBytes& f) {
      hashes.push_back(fnv1a64(*f));
    });
    for (int i = 0; i < 12; ++i)
      hub.join({"room" + std::to_string(i % 4), "x", {}}, {}, slots[i]);
    for (std::uint32_t t = 0; t < 120; ++t) {
      for (int i = 0; i < 12; ++i)
        slots[i]->post(standing(t + 1, static_cast<float>(i)));
      hub.run_tick(t);
    }
    return hashes;
  };
  EXPECT_EQ(run(1), run(2));
}

}  // namespace
}  // namespace embody::server
