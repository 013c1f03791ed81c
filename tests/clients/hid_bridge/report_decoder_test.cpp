// Decoding recorded reports to known poses, axis/handedness conversion, bad reports.
#include "embody/hid_bridge/report_decoder.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "embody/hid_bridge/recorded_device.h"
#include "hid_bridge_test_util.h"

namespace embody::hid_bridge {
namespace {

using test::data_path;
using test::profile_path;

// Q15 quaternions: ~1e-4 rad of quantisation; positions are f32 in the DIY layout.
constexpr float kQ15Rad = 1e-3f;  // also the float acos resolution of EXPECT_QUAT_NEAR

std::vector<std::uint8_t> first_report(const std::string& recording) {
  const Recording r = load_recording(data_path(recording));
  for (const RecordedEvent& e : r.events) {
    if (e.kind == RecordedEvent::Kind::kReport)
      return e.bytes;
  }
  return {};
}

TEST(ReportDecoder, DiyRecordingDecodesToTheRecordedPose) {
  const Profile p = load_profile_file(profile_path("embody-diy-3point.json"));
  PointSamples s;
  ASSERT_EQ(decode_report(p, first_report("diy_standing.hidrec"), s), ReportStatus::kOk);
  for (const PointSample& point : s)
    EXPECT_TRUE(point.valid);
  EXPECT_VEC3_NEAR(s[0].position_ts, test::kHmdPosition, 1e-6f);
  EXPECT_QUAT_NEAR(s[0].orientation_ts, test::kHmdOrientation, kQ15Rad);
  EXPECT_VEC3_NEAR(s[1].position_ts, test::kLeftPosition, 1e-6f);
  EXPECT_QUAT_NEAR(s[1].orientation_ts, test::kLeftOrientation, kQ15Rad);
  EXPECT_VEC3_NEAR(s[2].position_ts, test::kRightPosition, 1e-6f);
  EXPECT_QUAT_NEAR(s[2].orientation_ts, test::kRightOrientation, kQ15Rad);
  EXPECT_NEAR(glm::length(s[0].orientation_ts), 1.f, 1e-6f);
}

TEST(ReportDecoder, HydraRecordingMapsDeviceAxesToProtocolAxes) {
  const Profile p = load_profile_file(profile_path("razer-hydra.json"));
  PointSamples s;
  ASSERT_EQ(decode_report(p, first_report("hydra_hands.hidrec"), s), ReportStatus::kOk);
  EXPECT_FALSE(s[0].valid);  // the Hydra has no HMD
  ASSERT_TRUE(s[1].valid);
  ASSERT_TRUE(s[2].valid);
  // Raw mm (x right, y toward the user, z down) -> protocol (x, -z, y) in metres.
  EXPECT_VEC3_NEAR(s[1].position_ts, glm::vec3(-0.200f, -0.300f, 0.150f), 1e-6f);
  EXPECT_VEC3_NEAR(s[2].position_ts, glm::vec3(0.250f, -0.250f, 0.100f), 1e-6f);
  EXPECT_QUAT_NEAR(s[1].orientation_ts, glm::quat(1.f, 0.f, 0.f, 0.f), 1e-3f);
  // +90 degrees about the device's z (down) is -90 degrees about the protocol's +Y (up).
  EXPECT_QUAT_NEAR(s[2].orientation_ts, test::yaw_deg(-90.f), 1e-3f);
}

Profile one_point_profile(const std::string& point_json) {
  return parse_profile(
      R"({"format": "embody-hid-profile", "version": 1, "name": "t", "match": {"usage_page": 65280},
          "report": {"id": 0, "size": 22}, "points": {"hmd": )" +
          point_json + "}}",
      "t.json");
}

template <typename T>
void put(std::vector<std::uint8_t>& r, std::size_t offset, T v) {
  std::memcpy(r.data() + offset, &v, sizeof v);  // tests run little-endian
}

TEST(ReportDecoder, LeftHandedYawBecomesTheMirroredYaw) {
  // A Unity-style frame: x right, y up, z forward (left-handed). +90 degrees about its y turns
  // forward onto right, which in the protocol is -90 degrees about +Y.
  const Profile p = one_point_profile(
      R"({"position": {"offset": 0, "type": "i16", "scale": 0.001},
          "orientation": {"kind": "quaternion", "offset": 6, "type": "f32", "order": "xyzw"},
          "frame": {"axes": ["+x", "+y", "-z"], "handedness": "left"}})");
  std::vector<std::uint8_t> r(22, 0);
  put<std::int16_t>(r, 0, 100);
  put<std::int16_t>(r, 2, 1500);
  put<std::int16_t>(r, 4, 400);  // 0.4 m forward
  const float s = std::sqrt(0.5f);
  put<float>(r, 6, 0.f);
  put<float>(r, 10, s);
  put<float>(r, 14, 0.f);
  put<float>(r, 18, s);
  PointSamples out;
  ASSERT_EQ(decode_report(p, r, out), ReportStatus::kOk);
  ASSERT_TRUE(out[0].valid);
  EXPECT_VEC3_NEAR(out[0].position_ts, glm::vec3(0.1f, 1.5f, -0.4f), 1e-6f);
  EXPECT_QUAT_NEAR(out[0].orientation_ts, test::yaw_deg(-90.f), 1e-3f);
  // And the rotated forward vector agrees: device forward turned right = protocol +X.
  EXPECT_VEC3_NEAR(out[0].orientation_ts * glm::vec3(0.f, 0.f, -1.f), glm::vec3(1.f, 0.f, 0.f),
                   1e-3f);
}

TEST(ReportDecoder, EulerDegreesYawPitchRoll) {
  const Profile p = one_point_profile(
      R"({"orientation": {"kind": "euler", "offset": 0, "type": "i16", "scale": 0.01, "unit": "deg", "order": "yxz"}})");
  std::vector<std::uint8_t> r(22, 0);
  put<std::int16_t>(r, 0, 9000);   // yaw 90 degrees
  put<std::int16_t>(r, 2, -3000);  // pitch -30 degrees
  put<std::int16_t>(r, 4, 0);
  PointSamples out;
  ASSERT_EQ(decode_report(p, r, out), ReportStatus::kOk);
  ASSERT_TRUE(out[0].valid);
  const glm::quat expected =
      test::yaw_deg(90.f) * glm::angleAxis(glm::radians(-30.f), glm::vec3(1.f, 0.f, 0.f));
  EXPECT_QUAT_NEAR(out[0].orientation_ts, expected, 1e-3f);
  EXPECT_VEC3_NEAR(out[0].position_ts, glm::vec3(0.f), 0.f);  // no position in this profile
}

TEST(ReportDecoder, BigEndianIntegers) {
  Profile p = one_point_profile(R"({"position": {"offset": 0, "type": "i32", "scale": 1e-6}})");
  p.endian = Endian::kBig;
  std::vector<std::uint8_t> r(22, 0);
  r[0] = 0xFF, r[1] = 0xF0, r[2] = 0xBD, r[3] = 0xC0;  // -1000000
  PointSamples out;
  ASSERT_EQ(decode_report(p, r, out), ReportStatus::kOk);
  EXPECT_FLOAT_EQ(out[0].position_ts.x, -1.f);
}

TEST(ReportDecoder, OtherReportIdsAndShortReportsAreRefused) {
  const Profile p = load_profile_file(profile_path("embody-diy-3point.json"));
  std::vector<std::uint8_t> r = first_report("diy_standing.hidrec");
  PointSamples out;
  out[0].valid = true;
  r[0] = 2;
  EXPECT_EQ(decode_report(p, r, out), ReportStatus::kWrongReportId);
  r[0] = 1;
  r.resize(63);
  EXPECT_EQ(decode_report(p, r, out), ReportStatus::kTooShort);
  EXPECT_TRUE(out[0].valid);  // untouched
  EXPECT_EQ(to_string(ReportStatus::kTooShort), "too_short");
}

TEST(ReportDecoder, ClearedValidBitMarksOnlyThatPointInvalid) {
  const Profile p = load_profile_file(profile_path("embody-diy-3point.json"));
  std::vector<std::uint8_t> r = first_report("diy_standing.hidrec");
  r[3] = 0b101;
  PointSamples out;
  ASSERT_EQ(decode_report(p, r, out), ReportStatus::kOk);
  EXPECT_TRUE(out[0].valid);
  EXPECT_FALSE(out[1].valid);
  EXPECT_TRUE(out[2].valid);
}

TEST(ReportDecoder, GarbageQuaternionOrNanPositionMarksThePointInvalid) {
  const Profile p = load_profile_file(profile_path("embody-diy-3point.json"));
  std::vector<std::uint8_t> r = first_report("diy_standing.hidrec");
  put<std::int16_t>(r, 16, 0);  // hmd quaternion all zero
  put<std::int16_t>(r, 18, 0);
  put<std::int16_t>(r, 20, 0);
  put<std::int16_t>(r, 22, 0);
  put<float>(r, 24, std::nanf(""));  // left x
  put<float>(r, 48, 40.f);           // right y beyond 32 m
  PointSamples out;
  ASSERT_EQ(decode_report(p, r, out), ReportStatus::kOk);
  EXPECT_FALSE(out[0].valid);
  EXPECT_FALSE(out[1].valid);
  EXPECT_FALSE(out[2].valid);
}

}  // namespace
}  // namespace embody::hid_bridge
