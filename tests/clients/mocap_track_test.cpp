#include "embody/replay/mocap_track.h"

#include <cmath>
#include <set>
#include <utility>

#include <gtest/gtest.h>

#include "embody/proto/binary.h"

namespace embody::replay {
namespace {

double distance(const proto::Vec3& a, const proto::Vec3& b) {
  const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

const std::shared_ptr<const MocapClip>& walk_clip() {
  static const auto clips = load_clips({std::string(EMBODY_MOCAP_DIR) + "/cc_006_01_walk.bvh"});
  return clips.front();
}

TEST(MocapTrack, ClipStartsAtTheOriginPlusTheOffset) {
  MocapTrack track(walk_clip(), TrackOptions{0.0, 1.0, true, {2.f, 0.f, -3.f}});
  const proto::PoseMessage p = track.sample(0.0);
  EXPECT_NEAR(p.devices[0].position_ws.x, 2.0, 1e-5);
  EXPECT_NEAR(p.devices[0].position_ws.z, -3.0, 1e-5);
  EXPECT_GT(p.devices[0].position_ws.y, 1.2);  // eyes of a standing adult
  EXPECT_LT(p.devices[0].position_ws.y, 2.0);
  EXPECT_EQ(p.valid_mask, 0b111);
}

TEST(MocapTrack, EverySampleEncodesAsAValidPose) {
  MocapTrack track(walk_clip(), TrackOptions{});
  std::array<std::uint8_t, proto::kPoseBinaryBytes> bytes{};
  for (double t = 0.0; t < 3.0 * walk_clip()->duration_s(); t += 1.0 / 72.0) {
    ASSERT_TRUE(proto::encode_pose_binary(track.sample(t), bytes).ok()) << "t = " << t;
  }
}

TEST(MocapTrack, LoopingNeverJumpsAtTheLoopPoint) {
  MocapTrack track(walk_clip(), TrackOptions{0.0, 1.0, true, {}});
  const double dt = 1.0 / 72.0;
  proto::PoseMessage previous = track.sample(0.0);
  for (double t = dt; t < 2.5 * walk_clip()->duration_s(); t += dt) {
    const proto::PoseMessage p = track.sample(t);
    for (std::size_t d = 0; d < proto::kDeviceCount; ++d) {
      // The server's jump check allows 0.25 m + 12 m/s · dt; real motion stays far below.
      ASSERT_LT(distance(p.devices[d].position_ws, previous.devices[d].position_ws), 0.1)
          << "t = " << t << " device " << d;
    }
    previous = p;
  }
}

TEST(MocapTrack, EndsWithTheClipWhenNotLooping) {
  MocapTrack track(walk_clip(), TrackOptions{0.0, 2.0, false, {}});
  EXPECT_TRUE(track.active(0.0));
  EXPECT_TRUE(track.active(walk_clip()->duration_s() / 2.0 - 0.01));
  EXPECT_FALSE(track.active(walk_clip()->duration_s() / 2.0 + 0.01));
}

TEST(GridOffset, PlacesEveryUserApart) {
  std::set<std::pair<float, float>> seen;
  for (std::size_t i = 0; i < 20; ++i) {
    const proto::Vec3 o = grid_offset(i, 20, 1.5);
    EXPECT_EQ(o.y, 0.f);
    EXPECT_LE(std::abs(o.x), 4.0);
    seen.insert({o.x, o.z});
  }
  EXPECT_EQ(seen.size(), 20u);
}

}  // namespace
}  // namespace embody::replay
