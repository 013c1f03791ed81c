// Profile parsing: the bundled profiles load; bad profiles fail with "file: field: reason".
#include "embody/hid_bridge/profile.h"

#include <gtest/gtest.h>

#include <string>

#include "hid_bridge_test_util.h"

namespace embody::hid_bridge {
namespace {

// A minimal valid profile; tests replace pieces of it.
std::string minimal(
    const std::string& points = R"("hmd": {"position": {"offset": 1, "type": "f32"}})",
    const std::string& extra = "") {
  return R"({"format": "embody-hid-profile", "version": 1, "name": "t", "match": {"usage_page": 65280},
             "report": {"id": 1, "size": 16}, "frame": {"axes": ["+x", "+y", "+z"], "handedness": "right"},)" +
         extra + R"("points": {)" + points + "}}";
}

std::string error_of(const std::string& json) {
  try {
    parse_profile(json, "bad.json");
  } catch (const ProfileError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Profile, BundledDiyProfileLoads) {
  const Profile p = load_profile_file(test::profile_path("embody-diy-3point.json"));
  EXPECT_EQ(p.name, "embody-diy-3point");
  EXPECT_EQ(p.report_id, 1);
  EXPECT_EQ(p.report_bytes, 64u);
  EXPECT_EQ(p.match.usage_page, 0xFF45);
  for (const PointLayout& pt : p.points) {
    EXPECT_TRUE(pt.present);
    EXPECT_TRUE(pt.valid.has_value());
    EXPECT_EQ(pt.orientation.kind, OrientationKind::kQuaternion);
  }
  EXPECT_EQ(p.points[2].position.offset, 44u);
  EXPECT_EQ(p.points[2].orientation.field.offset, 56u);
}

TEST(Profile, BundledHydraProfileLoadsWithItsInitReport) {
  const Profile p = load_profile_file(test::profile_path("razer-hydra.json"));
  EXPECT_EQ(p.match.vendor_id, 0x1532);
  EXPECT_EQ(p.match.product_id, 0x0300);
  EXPECT_EQ(p.match.interface_number, 0);
  EXPECT_FALSE(p.points[0].present);
  ASSERT_EQ(p.init.size(), 1u);
  EXPECT_EQ(p.init[0].bytes.size(), 91u);
  EXPECT_EQ(p.init[0].interface_number, 1);
  EXPECT_EQ(p.points[1].frame.determinant(), 1);
}

TEST(Profile, DirectoryLoadsEveryProfileSortedByFile) {
  const auto all = load_profile_dir(EMBODY_HID_PROFILES_DIR);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "embody-diy-3point");
  EXPECT_EQ(all[1].name, "razer-hydra");
}

TEST(Profile, MinimalProfileParses) {
  const Profile p = parse_profile(minimal(), "ok.json");
  EXPECT_TRUE(p.points[0].present);
  EXPECT_FALSE(p.points[1].present);
  EXPECT_EQ(p.points[0].orientation.kind, OrientationKind::kNone);
}

TEST(Profile, NotJsonNamesTheFile) {
  EXPECT_EQ(error_of("{nope").rfind("bad.json: (top level): not valid JSON", 0), 0u)
      << error_of("{nope");
}

TEST(Profile, MissingFieldIsNamedByPath) {
  EXPECT_EQ(error_of(minimal(R"("hmd": {"position": {"type": "f32"}})")),
            "bad.json: points.hmd.position.offset: required field is missing");
}

TEST(Profile, UnknownFieldIsAnError) {
  EXPECT_EQ(error_of(minimal(R"("left": {"postion": {"offset": 1, "type": "f32"}})")),
            "bad.json: points.left.postion: unknown field (allowed here: valid, position, "
            "orientation, frame)");
}

TEST(Profile, UnknownTypeIsAnError) {
  EXPECT_EQ(error_of(minimal(R"("hmd": {"position": {"offset": 1, "type": "float"}})")),
            "bad.json: points.hmd.position.type: unknown type \"float\" (use u8, i8, u16, i16, "
            "u32, i32, f32 or f64)");
}

TEST(Profile, FieldBeyondTheReportIsAnError) {
  EXPECT_EQ(error_of(minimal(R"("hmd": {"position": {"offset": 8, "type": "f32"}})")),
            "bad.json: points.hmd.position.offset: ends at byte 20, beyond report.size 16");
}

TEST(Profile, HandednessMustMatchTheAxes) {
  const std::string j = minimal(
      R"("hmd": {"position": {"offset": 1, "type": "i8"}, "frame": {"axes": ["+x", "+y", "-z"], "handedness": "right"}})");
  EXPECT_EQ(error_of(j),
            "bad.json: points.hmd.frame.axes: these axes map a left-handed device frame onto the "
            "protocol's right-handed one, but handedness says \"right\": negate one axis or fix "
            "handedness");
}

TEST(Profile, AxisUsedTwiceIsAnError) {
  const std::string j = minimal(
      R"("hmd": {"position": {"offset": 1, "type": "i8"}, "frame": {"axes": ["+x", "+x", "+z"], "handedness": "right"}})");
  EXPECT_EQ(error_of(j), "bad.json: points.hmd.frame.axes[1]: device axis x is used twice");
}

TEST(Profile, QuaternionOrderMustNameEachComponentOnce) {
  const std::string j = minimal(
      R"("hmd": {"orientation": {"kind": "quaternion", "offset": 1, "type": "i16", "order": "xxyz"}})");
  EXPECT_EQ(error_of(j),
            "bad.json: points.hmd.orientation.order: must name x, y, z and w once each, like "
            "\"xyzw\", got \"xxyz\"");
}

TEST(Profile, EulerNeedsAUnit) {
  const std::string j = minimal(
      R"("hmd": {"orientation": {"kind": "euler", "offset": 1, "type": "i16", "order": "yxz"}})");
  EXPECT_EQ(error_of(j), "bad.json: points.hmd.orientation.unit: required field is missing");
}

TEST(Profile, MatchWithoutVendorOrUsagePageIsAnError) {
  std::string j = minimal();
  j.replace(j.find(R"({"usage_page": 65280})"), 21, R"({"usage": 1})");
  EXPECT_EQ(error_of(j),
            "bad.json: match: give vendor_id (with product_id) or usage_page, or every device "
            "would match");
}

TEST(Profile, BadHexIdIsAnError) {
  std::string j = minimal();
  j.replace(j.find(R"({"usage_page": 65280})"), 21, R"({"vendor_id": "0x12G9"})");
  EXPECT_EQ(error_of(j),
            "bad.json: match.vendor_id: must be an integer or a hex string like \"0x1209\", got "
            "\"0x12G9\"");
}

TEST(Profile, ValidBitOutOfRangeIsAnError) {
  EXPECT_EQ(
      error_of(minimal(
          R"("hmd": {"valid": {"offset": 1, "bit": 8}, "position": {"offset": 1, "type": "i8"}})")),
      "bad.json: points.hmd.valid.bit: must be in [0, 7], got 8");
}

TEST(Profile, PointWithoutPositionOrOrientationIsAnError) {
  EXPECT_EQ(error_of(minimal(R"("right": {})")),
            "bad.json: points.right: needs a position, an orientation or both");
}

TEST(Profile, MissingFileIsAnError) {
  try {
    load_profile_file("/nonexistent/p.json");
    FAIL() << "no error";
  } catch (const ProfileError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/p.json: (file): cannot be opened for reading");
  }
}

TEST(AxisMap, DeterminantCountsSwapsAndFlips) {
  EXPECT_EQ((AxisMap{{0, 1, 2}, {1, 1, 1}}).determinant(), 1);
  EXPECT_EQ((AxisMap{{0, 1, 2}, {1, 1, -1}}).determinant(), -1);
  EXPECT_EQ((AxisMap{{0, 2, 1}, {1, -1, 1}}).determinant(), 1);
  EXPECT_EQ((AxisMap{{0, 2, 1}, {1, 1, 1}}).determinant(), -1);
  EXPECT_EQ((AxisMap{{1, 2, 0}, {1, 1, 1}}).determinant(), 1);
}

TEST(DeviceMatch, EveryGivenFieldMustMatch) {
  DeviceMatch m;
  m.vendor_id = 0x1532;
  m.product_id = 0x0300;
  m.interface_number = 0;
  HidDeviceInfo info;
  info.vendor_id = 0x1532;
  info.product_id = 0x0300;
  info.interface_number = 0;
  EXPECT_TRUE(matches(m, info));
  info.interface_number = 1;
  EXPECT_FALSE(matches(m, info));
}

}  // namespace
}  // namespace embody::hid_bridge
