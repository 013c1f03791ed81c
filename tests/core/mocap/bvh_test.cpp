#include "embody/mocap/bvh.h"

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "embody_test_matchers.h"

namespace embody::mocap {
namespace {

constexpr const char* kTwoJoints = R"(HIERARCHY
ROOT root
{
  OFFSET 0 1 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT child
  {
    OFFSET 0 0 1
    CHANNELS 3 Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 1 0 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 0 0 0 0 0 0 0 0
1 2 3 90 0 0 90 90 0
)";

TEST(BvhReader, ReadsJointsChannelsAndEndSites) {
  const BvhClip clip = parse_bvh(kTwoJoints, "two.bvh");
  ASSERT_EQ(clip.joints.size(), 3u);
  EXPECT_EQ(clip.joints[1].name, "child");
  EXPECT_EQ(clip.joints[1].parent, 0);
  EXPECT_EQ(clip.joints[2].name, "child_End");
  EXPECT_TRUE(clip.joints[2].end_site);
  EXPECT_EQ(clip.channel_count, 9u);
  EXPECT_EQ(clip.joints[1].first_channel, 6u);
  EXPECT_EQ(clip.frame_count, 2u);
  EXPECT_DOUBLE_EQ(clip.frame_time_s, 0.5);
  EXPECT_EQ(clip.find("child"), 1);
  EXPECT_EQ(clip.find("nobody"), -1);
}

TEST(BvhReader, RootPositionChannelsAddToTheOffset) {
  const BvhClip clip = parse_bvh(kTwoJoints, "two.bvh");
  Pose pose;
  forward_kinematics(clip, 0, pose);
  EXPECT_VEC3_NEAR(glm::vec3(pose.position[0]), glm::vec3(0, 1, 0), 1e-6f);
  EXPECT_VEC3_NEAR(glm::vec3(pose.position[2]), glm::vec3(1, 1, 1), 1e-6f);
  forward_kinematics(clip, 1, pose);
  EXPECT_VEC3_NEAR(glm::vec3(pose.position[0]), glm::vec3(1, 3, 3), 1e-6f);
}

TEST(BvhReader, RotationsApplyInTheListedChannelOrder) {
  const BvhClip clip = parse_bvh(kTwoJoints, "two.bvh");
  Pose pose;
  forward_kinematics(clip, 1, pose);
  // Root: Rz(90) maps the child's offset (0,0,1) to itself; the child's X then Y rotation (listed
  // order, R = Rx(90) * Ry(90)) maps the End Site offset (1,0,0): Ry(90)(1,0,0) = (0,0,-1), then
  // Rx(90)(0,0,-1) = (0,1,0); the root's Rz(90) turns that into (-1,0,0).
  EXPECT_VEC3_NEAR(glm::vec3(pose.position[1]), glm::vec3(1, 3, 4), 1e-6f);
  EXPECT_VEC3_NEAR(glm::vec3(pose.position[2]), glm::vec3(0, 3, 4), 1e-6f);
}

TEST(BvhReader, ReportsTruncatedMotionWithFileAndLine) {
  std::string text = kTwoJoints;
  text.resize(text.size() - 6);  // cut the last frame short
  try {
    parse_bvh(text, "short.bvh");
    FAIL() << "expected BvhError";
  } catch (const BvhError& e) {
    EXPECT_NE(std::string(e.what()).find("short.bvh:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("motion data ends in frame 1 of 2"), std::string::npos)
        << e.what();
  }
}

TEST(BvhReader, RejectsAnUnknownChannelByName) {
  std::string text = kTwoJoints;
  text.replace(text.find("Xrotation Yrotation Zrotation"), 9, "Wrotation");
  try {
    parse_bvh(text, "bad.bvh");
    FAIL() << "expected BvhError";
  } catch (const BvhError& e) {
    EXPECT_EQ(std::string(e.what()), "bad.bvh:9: unknown channel 'Wrotation'");
  }
}

TEST(BvhReader, RejectsTextThatIsNotBvh) {
  EXPECT_THROW(parse_bvh("hello world", "hello.txt"), BvhError);
  EXPECT_THROW(parse_bvh("", "empty.bvh"), BvhError);
}

TEST(BvhReader, ReadsAStreamFromWhereItStandsAndNamesItsSourceInErrors) {
  std::istringstream in(std::string("preamble\n") + kTwoJoints);
  std::string preamble;
  std::getline(in, preamble);  // a caller may have consumed a header of its own
  const BvhClip clip = read_bvh(in, "stream");
  EXPECT_EQ(clip.joints.size(), 3u);
  EXPECT_EQ(clip.frame_count, 2u);
  std::istringstream bad("HIERARCHY\nROOT root\n{\n  OFFSET 0 1\n}\n");
  try {
    read_bvh(bad, "pipe");
    FAIL() << "expected BvhError";
  } catch (const BvhError& e) {
    EXPECT_EQ(std::string(e.what()), "pipe:5: expected a number for OFFSET z, found '}'");
  }
}

TEST(BvhReader, ReportsAMissingFile) {
  try {
    read_bvh_file("/nonexistent/clip.bvh");
    FAIL() << "expected BvhError";
  } catch (const BvhError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/clip.bvh: cannot open the file");
  }
}

TEST(BvhReader, DropsLeadingFrames) {
  BvhClip clip = parse_bvh(kTwoJoints, "two.bvh");
  clip.drop_leading_frames(1);
  EXPECT_EQ(clip.frame_count, 1u);
  EXPECT_DOUBLE_EQ(clip.frame(0)[0], 1.0);
}

TEST(BvhFiles, ListsAFoldersClipsSortedAndNothingForAMissingFolder) {
  const std::vector<std::string> files = list_bvh_files(EMBODY_MOCAP_DIR);
  ASSERT_EQ(files.size(), 10u);  // data/mocap: the ten CMU clips (README.md is not one)
  EXPECT_TRUE(std::is_sorted(files.begin(), files.end()));
  for (const std::string& f : files) {
    EXPECT_TRUE(f.ends_with(".bvh")) << f;
  }
  EXPECT_TRUE(list_bvh_files("/nonexistent/folder").empty());
}

}  // namespace
}  // namespace embody::mocap
