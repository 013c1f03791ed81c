// Calibration from a standing pose: yaw, translation and per-point orientation offsets.
#include "embody/hid_bridge/calibration.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "hid_bridge_test_util.h"

namespace embody::hid_bridge {
namespace {

PointSample sample(glm::vec3 p, glm::quat q) {
  PointSample s;
  s.valid = true;
  s.position_ts = p;
  s.orientation_ts = q;
  return s;
}

TEST(Calibration, HmdDeviceIsTurnedToMinusZAndMovedToTheOrigin) {
  // Standing at (1, 1.6, 2) looking down +X (yaw -90), hands 0.25 m to either side, a little
  // forward, the controllers mounted 20 degrees pitched up.
  const glm::quat face = test::yaw_deg(-90.f);
  const glm::quat pitch = glm::angleAxis(glm::radians(20.f), glm::vec3(1.f, 0.f, 0.f));
  StandingSample s{
      "dev",
      {sample({1.f, 1.6f, 2.f}, face * pitch), sample({1.1f, 0.8f, 1.75f}, face * pitch),
       sample({1.1f, 0.8f, 2.25f}, face * pitch)}};
  const CalibrationResult r = calibrate_standing({s}, {});
  ASSERT_TRUE(r.ok()) << r.error;
  const DeviceCalibration& c = r.devices[0];
  EXPECT_NEAR(c.yaw_rad, glm::radians(90.f), 1e-5f);
  const PointSample hmd = c.apply(0, s.points[0]);
  EXPECT_VEC3_NEAR(hmd.position_ts, glm::vec3(0.f, 1.6f, 0.f), 1e-5f);
  EXPECT_QUAT_NEAR(hmd.orientation_ts, glm::quat(1.f, 0.f, 0.f, 0.f), 1e-3f);
  const PointSample left = c.apply(1, s.points[1]);
  EXPECT_VEC3_NEAR(left.position_ts, glm::vec3(-0.25f, 0.8f, -0.1f), 1e-5f);
  EXPECT_QUAT_NEAR(left.orientation_ts, glm::quat(1.f, 0.f, 0.f, 0.f), 1e-3f);
  // After calibration, turning the head 30 degrees left turns the world pose 30 degrees left.
  const PointSample turned =
      c.apply(0, sample({1.f, 1.6f, 2.f}, test::yaw_deg(30.f) * face * pitch));
  EXPECT_QUAT_NEAR(turned.orientation_ts, test::yaw_deg(30.f), 1e-3f);
}

TEST(Calibration, EyeHeightMovesTheHmdToIt) {
  StandingSample s{
      "dev",
      {sample({0.f, 1.5f, 0.f}, glm::quat(1.f, 0.f, 0.f, 0.f)), PointSample{}, PointSample{}}};
  CalibrationOptions o;
  o.eye_height_m = 1.7f;
  const CalibrationResult r = calibrate_standing({s}, o);
  ASSERT_TRUE(r.ok());
  EXPECT_VEC3_NEAR(r.devices[0].apply(0, s.points[0]).position_ts, glm::vec3(0.f, 1.7f, 0.f),
                   1e-5f);
}

TEST(Calibration, HandsOnlyDeviceIsPutUnderTheHmd) {
  StandingSample head{
      "head",
      {sample({0.f, 1.638f, 0.f}, glm::quat(1.f, 0.f, 0.f, 0.f)), PointSample{}, PointSample{}}};
  // A Hydra-like base: the user faces its +Z, hands at y = -0.3.
  StandingSample hands{"hands",
                       {PointSample{}, sample({0.2f, -0.3f, 0.4f}, test::yaw_deg(180.f)),
                        sample({-0.2f, -0.3f, 0.4f}, test::yaw_deg(180.f))}};
  const CalibrationResult r = calibrate_standing({hands, head}, {});
  ASSERT_TRUE(r.ok()) << r.error;
  const DeviceCalibration& c = r.devices[0];
  EXPECT_NEAR(std::abs(c.yaw_rad), glm::radians(180.f), 1e-4f);
  const glm::vec3 left = c.apply(1, hands.points[1]).position_ts;
  const glm::vec3 right = c.apply(2, hands.points[2]).position_ts;
  EXPECT_VEC3_NEAR(left, glm::vec3(-0.2f, 1.638f * kWristToEyeHeightRatio, 0.f), 1e-5f);
  EXPECT_VEC3_NEAR(right, glm::vec3(0.2f, 1.638f * kWristToEyeHeightRatio, 0.f), 1e-5f);
}

TEST(Calibration, DeviceWithoutHmdOrBothHandsFails) {
  StandingSample s{
      "lonely",
      {PointSample{}, sample({0.f, 1.f, 0.f}, glm::quat(1.f, 0.f, 0.f, 0.f)), PointSample{}}};
  const CalibrationResult r = calibrate_standing({s}, {});
  EXPECT_EQ(r.error,
            "lonely: needs the HMD or both hands tracked in the standing pose to calibrate");
}

TEST(Calibration, SaveAndLoadRoundTrip) {
  DeviceCalibration c;
  c.profile = "embody-diy-3point";
  c.yaw_rad = 0.5f;
  c.translation_ws = {1.f, 2.f, 3.f};
  c.orientation_offset[2] = test::yaw_deg(12.f);
  const auto path = std::filesystem::temp_directory_path() / "embody_hid_calibration_test.json";
  save_calibration(path, {c});
  const auto loaded = load_calibration(path);
  std::filesystem::remove(path);
  ASSERT_EQ(loaded.size(), 1u);
  EXPECT_EQ(loaded[0].profile, c.profile);
  EXPECT_NEAR(loaded[0].yaw_rad, 0.5f, 1e-6f);
  EXPECT_VEC3_NEAR(loaded[0].translation_ws, c.translation_ws, 1e-6f);
  EXPECT_QUAT_NEAR(loaded[0].orientation_offset[2], c.orientation_offset[2], 1e-3f);
}

}  // namespace
}  // namespace embody::hid_bridge
