// The whole bridge with recorded devices and a manual clock: poses out at the rate, points
// invalid when tracking or the device is lost, the device reopened when it returns.
#include "embody/hid_bridge/bridge.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "embody/hid_bridge/recorded_device.h"
#include "hid_bridge_test_util.h"

namespace embody::hid_bridge {
namespace {

using test::CapturingSink;
using test::to_glm;

constexpr std::uint8_t kAll = 0b111;

struct Rig {
  explicit Rig(const std::string& recording, bool loop = false)
      : opener(load_recording(test::data_path(recording)), clock, 0.0, loop) {}
  Bridge make(double rate_hz = 100.0) {
    BridgeDevice d;
    d.profile = load_profile_file(test::profile_path("embody-diy-3point.json"));
    d.opener = &opener;
    BridgeOptions o;
    o.send_rate_hz = rate_hz;
    o.reconnect_interval_s = 0.25;
    o.log = [this](std::string_view line) { log.emplace_back(line); };
    return Bridge({d}, sink, clock, o);
  }
  // Steps the bridge every 5 ms until `until_s`, returning the last pose sent.
  void run_until(Bridge& b, double until_s) {
    while (clock.now_s() < until_s - 1e-9) {
      b.step();
      clock.advance(0.005);
    }
    b.step();
  }
  ManualClock clock;
  RecordedOpener opener;
  CapturingSink sink;
  std::vector<std::string> log;
};

TEST(Bridge, StreamsTheRecordedPoseAtTheSendRate) {
  Rig rig("diy_standing.hidrec");
  Bridge b = rig.make(50.0);
  rig.run_until(b, 1.0);
  // 50 Hz for 1 s: t = 0, 0.02, ..., 1.0.
  ASSERT_EQ(rig.sink.poses.size(), 51u);
  const proto::PoseMessage& p = rig.sink.poses.back();
  EXPECT_EQ(p.seq, 51u);
  EXPECT_EQ(p.valid_mask, kAll);
  EXPECT_VEC3_NEAR(to_glm(p.devices[0].position_ws), test::kHmdPosition, 1e-6f);
  EXPECT_QUAT_NEAR(to_glm(p.devices[0].orientation_ws), test::kHmdOrientation, 1e-3f);
  EXPECT_VEC3_NEAR(to_glm(p.devices[1].position_ws), test::kLeftPosition, 1e-6f);
  EXPECT_VEC3_NEAR(to_glm(p.devices[2].position_ws), test::kRightPosition, 1e-6f);
  EXPECT_QUAT_NEAR(to_glm(p.devices[2].orientation_ws), test::kRightOrientation, 1e-3f);
  EXPECT_EQ(b.status(0).opens, 1u);
  EXPECT_GE(b.status(0).reports, 99u);
}

TEST(Bridge, DeviceLossInvalidatesItsPointsAndItsReturnRestoresThem) {
  Rig rig("diy_loss.hidrec");
  Bridge b = rig.make();
  auto mask_at = [&](double t) {
    rig.run_until(b, t);
    return b.current_pose().valid_mask;
  };
  EXPECT_EQ(mask_at(0.30), kAll);
  EXPECT_EQ(mask_at(0.45), 0b101);  // the left controller lost tracking (flag bit clear)
  EXPECT_EQ(mask_at(0.60), kAll);
  EXPECT_EQ(mask_at(1.02), 0);  // unplugged: everything invalid at once, not after a timeout
  EXPECT_FALSE(b.status(0).connected);
  EXPECT_EQ(b.status(0).losses, 1u);
  EXPECT_EQ(mask_at(1.90), 0);     // still away; reopen attempts fail quietly
  EXPECT_EQ(mask_at(2.40), kAll);  // plugged back at 2.0: reopened within reconnect_interval_s
  EXPECT_TRUE(b.status(0).connected);
  EXPECT_EQ(b.status(0).opens, 2u);
  EXPECT_EQ(mask_at(3.10), kAll);  // last report at 2.99, timeout 0.25 s
  EXPECT_EQ(mask_at(3.30), 0);     // silent (still connected): invalid after the timeout
  EXPECT_TRUE(b.status(0).connected);
  ASSERT_GE(rig.log.size(), 3u);
  EXPECT_EQ(rig.log[1],
            "embody-diy-3point: device lost; its points are invalid until it comes back");
  EXPECT_EQ(rig.log[2].rfind("embody-diy-3point: device back", 0), 0u);
  // Poses kept flowing the whole time (the server sees "untracked", not silence).
  EXPECT_NEAR(static_cast<double>(rig.sink.poses.size()), 3.3 * 100.0, 2.0);
}

TEST(Bridge, CalibrationIsAppliedToEveryPose) {
  Rig rig("diy_standing.hidrec");
  Bridge b = rig.make();
  rig.run_until(b, 0.1);
  CalibrationOptions o;
  o.orientation_offsets = false;
  const CalibrationResult r = calibrate_standing(b.standing_samples(), o);
  ASSERT_TRUE(r.ok()) << r.error;
  b.set_calibration(0, r.devices[0]);
  const proto::PoseMessage p = b.current_pose();
  EXPECT_VEC3_NEAR(to_glm(p.devices[0].position_ws), glm::vec3(0.f, test::kHmdPosition.y, 0.f),
                   1e-5f);
  EXPECT_QUAT_NEAR(to_glm(p.devices[0].orientation_ws), glm::quat(1.f, 0.f, 0.f, 0.f), 1e-3f);
  // The hands keep their place relative to the head: turned by -30 degrees about the HMD.
  const glm::vec3 left_rel = test::yaw_deg(-30.f) * (test::kLeftPosition - test::kHmdPosition);
  EXPECT_VEC3_NEAR(to_glm(p.devices[1].position_ws),
                   glm::vec3(left_rel.x, test::kLeftPosition.y, left_rel.z), 1e-4f);
}

TEST(Bridge, TwoDevicesMergeIntoOneUser) {
  ManualClock clock;
  RecordedOpener head(load_recording(test::data_path("diy_standing.hidrec")), clock, 0.0, false);
  RecordedOpener hands(load_recording(test::data_path("hydra_hands.hidrec")), clock, 0.0, false);
  BridgeDevice hydra{load_profile_file(test::profile_path("razer-hydra.json")), &hands, {}};
  BridgeDevice diy{load_profile_file(test::profile_path("embody-diy-3point.json")), &head, {}};
  CapturingSink sink;
  BridgeOptions o;
  o.log = [](std::string_view) {};
  Bridge b({hydra, diy}, sink, clock, o);  // the Hydra first: it wins the hands
  for (int i = 0; i < 20; ++i) {
    b.step();
    clock.advance(0.005);
  }
  const proto::PoseMessage p = b.current_pose();
  EXPECT_EQ(p.valid_mask, kAll);
  EXPECT_VEC3_NEAR(to_glm(p.devices[0].position_ws), test::kHmdPosition, 1e-6f);  // from the DIY
  EXPECT_VEC3_NEAR(to_glm(p.devices[1].position_ws), glm::vec3(-0.2f, -0.3f, 0.15f), 1e-6f);
}

}  // namespace
}  // namespace embody::hid_bridge
