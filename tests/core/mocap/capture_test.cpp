#include "embody/mocap/capture.h"

#include <string>

#include <gtest/gtest.h>

#include "embody_test_matchers.h"
#include "tiny_bvh.h"

namespace embody::mocap {
namespace {

using testing::mb_clip_with_tpose;

TEST(Capture, ReadsATinyMbClipInCmuUnitsAndDropsTheConverterTPose) {
  const BvhClip clip = parse_bvh(mb_clip_with_tpose(120), "tiny_mb.bvh");
  const Capture capture = load_capture(clip, "tiny_mb");
  EXPECT_EQ(capture.info.scheme, NamingScheme::kMb);
  EXPECT_EQ(capture.info.unit, "CMU units");
  EXPECT_NEAR(capture.info.metres_per_unit, 0.056444, 1e-6);
  EXPECT_TRUE(capture.info.dropped_tpose);
  EXPECT_EQ(capture.info.source_frames, 120u);
  EXPECT_NEAR(capture.info.source_fps, 120.0, 1e-6);
  EXPECT_NEAR(capture.info.floor_y_m, 0.02, 1e-6);  // the toe joints
  EXPECT_NEAR(capture.info.stature_m, 1.77, 1e-6);  // head top 1.79 m above the toes at 0.02 m
  // 119 frame intervals at 120 fps resampled to 60 Hz.
  ASSERT_EQ(capture.joints.size(), 60u);
  const JointPositions& p = capture.joints[0];
  EXPECT_VEC3_NEAR(glm::vec3(p[kLeftToe]), glm::vec3(0.4f, 0.f, 0.52f), 1e-6f);
  EXPECT_VEC3_NEAR(glm::vec3(p[kLeftAnkle]), glm::vec3(0.4f, 0.06f, 0.4f), 1e-6f);
  EXPECT_VEC3_NEAR(glm::vec3(p[kPelvis]), glm::vec3(0.3f, 0.9f, 0.4f), 1e-6f);
  EXPECT_VEC3_NEAR(glm::vec3(p[kNeck]), glm::vec3(0.3f, 1.5f, 0.4f), 1e-6f);
  EXPECT_VEC3_NEAR(glm::vec3(p[kHead]), glm::vec3(0.3f, 1.62f, 0.4f), 1e-6f);
  // Arms hang 85° down from the T-pose: the wrist is 0.54 m from the shoulder.
  EXPECT_NEAR(glm::length(p[kLeftWrist] - p[kLeftShoulder]), 0.54, 1e-6);
  EXPECT_LT(p[kLeftWrist].y, p[kLeftShoulder].y - 0.5);
  // One tick later the body has moved 0.5 m/s / 60 Hz forward.
  EXPECT_NEAR(capture.joints[1][kPelvis].z - p[kPelvis].z, 0.5 / 60.0, 1e-9);
}

TEST(Capture, SpineAndChestLieAtThirdsOfTheTrunk) {
  const Capture capture = load_capture(parse_bvh(mb_clip_with_tpose(10), "t"), "t");
  const JointPositions& p = capture.joints[0];
  // Trunk polyline: pelvis (0.90) -> Hips root and LowerBack (0.98) -> Spine -> Spine1 -> Neck
  // (1.50), all on one vertical line: 0.6 m long.
  EXPECT_NEAR(p[kSpine].y, 1.1, 1e-9);
  EXPECT_NEAR(p[kChest].y, 1.3, 1e-9);
}

// The tiny clip under a root on the floor, as Reallusion's exports put RL_BoneRoot.
std::string under_a_floor_root(const std::string& clip) {
  std::string text = clip;
  const std::size_t root = text.find("ROOT Hips");
  text.replace(root, 9,
               "ROOT Floor\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition "
               "Zrotation Yrotation Xrotation\nJOINT Hips");
  text.insert(text.find("MOTION"), "}\n");
  // Every motion line gains the floor root's six channels, all zero, in front.
  std::size_t at = text.find('\n', text.find("Frame Time:"));
  while (at != std::string::npos && at + 1 < text.size()) {
    text.insert(at + 1, "0 0 0 0 0 0 ");
    at = text.find('\n', at + 1);
  }
  return text;
}

TEST(Capture, TheTrunkStartsWhereTheLegsBranchOffNotAtAFloorRoot) {
  const Capture plain = load_capture(parse_bvh(mb_clip_with_tpose(10), "t"), "t");
  const Capture rooted =
      load_capture(parse_bvh(under_a_floor_root(mb_clip_with_tpose(10)), "r"), "r");
  ASSERT_EQ(rooted.joints.size(), plain.joints.size());
  const JointPositions& p = rooted.joints[0];
  EXPECT_VEC3_NEAR(glm::vec3(p[kPelvis]), glm::vec3(plain.joints[0][kPelvis]), 1e-6f);
  // The same thirds of the trunk as without the root (a chain through the floor would put the
  // spine near it).
  EXPECT_NEAR(p[kSpine].y, 1.1, 1e-9);
  EXPECT_NEAR(p[kChest].y, 1.3, 1e-9);
}

TEST(Capture, HeadsetLooksWhereTheBodyFacesWithEyesAheadOfTheHead) {
  const Capture capture = load_capture(parse_bvh(mb_clip_with_tpose(10), "t"), "t");
  const TrackedTick& tick = capture.tracking[0];
  // The tiny character faces +Z (its left is +X), so the HMD's -Z axis points along +Z.
  const glm::dvec3 forward = tick.hmd.rotation * glm::dvec3(0, 0, -1);
  EXPECT_VEC3_NEAR(glm::vec3(forward), glm::vec3(0, 0, 1), 1e-6f);
  const glm::dvec3 up = tick.hmd.rotation * glm::dvec3(0, 1, 0);
  EXPECT_VEC3_NEAR(glm::vec3(up), glm::vec3(0, 1, 0), 1e-6f);
  EXPECT_VEC3_NEAR(glm::vec3(tick.hmd.position), glm::vec3(0.3f, 1.645f, 0.51f), 1e-6f);
  EXPECT_NEAR(capture.eye_height_m, 1.645, 1e-6);
  // Controllers sit on the wrists; their -Z runs along the forearm (downwards here).
  EXPECT_VEC3_NEAR(glm::vec3(tick.left.position), glm::vec3(capture.joints[0][kLeftWrist]), 1e-9f);
  const glm::dvec3 along =
      glm::normalize(capture.joints[0][kLeftWrist] - capture.joints[0][kLeftElbow]);
  EXPECT_VEC3_NEAR(glm::vec3(tick.left.rotation * glm::dvec3(0, 0, -1)), glm::vec3(along), 1e-6f);
}

TEST(Capture, DetectsMetresAndCentimetresFromTheStandingHeight) {
  const Capture metres = load_capture(
      parse_bvh(testing::write_mb_bvh({{0, 1, 0, {}}, {0, 1, 0, {}}}, 0.01, 1.0), "m"), "m");
  EXPECT_EQ(metres.info.unit, "m");
  const Capture cm = load_capture(
      parse_bvh(testing::write_mb_bvh({{0, 1, 0, {}}, {0, 1, 0, {}}}, 0.01, 0.01), "cm"), "cm");
  EXPECT_EQ(cm.info.unit, "cm");
  EXPECT_NEAR(cm.joints[0][kHead].y, metres.joints[0][kHead].y, 1e-9);
}

TEST(Capture, KeepsAHeldTPoseAtTheStart) {
  // Both frames are the rest T-pose and the root does not jump: that is motion, not a converter's.
  const std::string text =
      testing::write_mb_bvh({{0, 1, 0, {}}, {0, 1, 0, {}}, {0, 1, 0.001, {}}}, 0.01);
  const Capture capture = load_capture(parse_bvh(text, "held"), "held");
  EXPECT_FALSE(capture.info.dropped_tpose);
  EXPECT_EQ(capture.info.source_frames, 3u);
}

TEST(Capture, RejectsASkeletonWithUnknownNames) {
  std::string text = mb_clip_with_tpose(4);
  for (const char* name : {"LeftUpLeg", "Hips"}) {
    for (std::size_t at = text.find(name); at != std::string::npos; at = text.find(name, at)) {
      text.replace(at, std::string(name).size(), "Bone");
    }
  }
  try {
    load_capture(parse_bvh(text, "odd.bvh"), "odd.bvh");
    FAIL() << "expected BvhError";
  } catch (const BvhError& e) {
    EXPECT_NE(std::string(e.what()).find("odd.bvh: unknown joint names"), std::string::npos);
  }
}

TEST(Capture, NamesTheMissingJointOfAKnownScheme) {
  std::string text = mb_clip_with_tpose(4);
  text.replace(text.find("LeftForeArm"), 11, "LeftForearm");
  try {
    load_capture(parse_bvh(text, "x"), "x.bvh");
    FAIL() << "expected BvhError";
  } catch (const BvhError& e) {
    EXPECT_EQ(std::string(e.what()), "x.bvh: the MB skeleton has no joint named 'LeftForeArm'");
  }
}

TEST(Capture, PointAlongWalksThePolylineByArcLength) {
  const std::vector<glm::dvec3> line = {{0, 0, 0}, {0, 1, 0}, {0, 1, 3}};
  EXPECT_VEC3_NEAR(glm::vec3(point_along(line, 0.5)), glm::vec3(0, 1, 1), 1e-9f);
  EXPECT_VEC3_NEAR(glm::vec3(point_along(line, 0.0)), glm::vec3(0, 0, 0), 1e-9f);
  EXPECT_VEC3_NEAR(glm::vec3(point_along(line, 1.0)), glm::vec3(0, 1, 3), 1e-9f);
}

struct RealClip {
  const char* file;
  NamingScheme scheme;
  const char* unit;
  bool tpose;
};

class RealClips : public ::testing::TestWithParam<RealClip> {};

TEST_P(RealClips, AreReadWithTheirSchemeUnitAndTPose) {
  const RealClip& c = GetParam();
  const std::string path = std::string(EMBODY_MOCAP_DIR) + "/" + c.file;
  const Capture capture = load_capture(read_bvh_file(path), c.file);
  EXPECT_EQ(capture.info.scheme, c.scheme);
  EXPECT_EQ(capture.info.unit, c.unit);
  EXPECT_EQ(capture.info.dropped_tpose, c.tpose);
  EXPECT_GT(capture.info.stature_m, 1.3);  // subject 131's rescaled file is 1.40 m
  EXPECT_LT(capture.info.stature_m, 2.1);
  EXPECT_GT(capture.eye_height_m, 1.3);
  EXPECT_LT(capture.eye_height_m, 1.9);
  // With the floor at y = 0 the lower toe rests near it.
  EXPECT_NEAR(std::min(capture.joints[0][kLeftToe].y, capture.joints[0][kRightToe].y), 0.0, 0.05);
}

INSTANTIATE_TEST_SUITE_P(
    Mocap, RealClips,
    ::testing::Values(RealClip{"cmu131_01_start_walk_stop_m.bvh", NamingScheme::kMax, "m", false},
                      RealClip{"cc_007_06_walk.bvh", NamingScheme::kCc3, "cm", true},
                      // Frame 0 of this one continues smoothly into frame 1: it is motion.
                      RealClip{"cc_006_01_walk.bvh", NamingScheme::kCc3, "cm", false},
                      RealClip{"cc_002_06_bend_scoop_pickup_excerpt.bvh", NamingScheme::kCc3, "cm",
                               true}));

}  // namespace
}  // namespace embody::mocap
