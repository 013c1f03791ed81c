// The database built from captures: subjects from file names, and a capture's frames in the HMD's
// heading space, in eye heights.
#include "embody/motion_db/capture_database.h"

#include <gtest/gtest.h>

#include "embody/core/match_features.h"
#include "tiny_bvh.h"

namespace embody::motion_db {
namespace {

using namespace embody::mocap;

TEST(MatchDatabase, TheSubjectIsTheThreeDigitsAfterTheConvertersPrefix) {
  EXPECT_EQ(subject_of("data/mocap/cc_007_06_walk.bvh"), "007");
  EXPECT_EQ(subject_of("/x/corpus/cc_005_12.bvh"), "005");
  EXPECT_EQ(subject_of("cmu131_01_start_walk_stop_m.bvh"), "131");
  EXPECT_EQ(subject_of("walk.bvh"), "");
  EXPECT_EQ(subject_of("cc_x07_01.bvh"), "");
}

TEST(MatchDatabase, ACapturesFramesAreStoredInEyeHeightsUnderTheHmd) {
  const Capture capture = load_capture(parse_bvh(mocap::testing::mb_clip_with_tpose(120, 0.0), "t"),
                                       "t", CaptureOptions{});
  core::MotionDatabaseBuilder builder;
  add_capture(capture, builder);
  ASSERT_EQ(builder.frame_count(), int(capture.joints.size()));
  const core::MotionDatabaseStorage storage = builder.build({}, 60.f);
  const core::MotionDatabase db = storage.view();
  ASSERT_TRUE(core::valid(db));
  const double h = capture.eye_height_m;
  const core::MatchPose& pose = db.poses[0];
  const JointPositions& j = capture.joints[0];
  // Heights: the pelvis relative to the eyes, the ankles above the floor.
  EXPECT_NEAR(pose.pelvis_hs.y, (j[kPelvis].y - capture.tracking[0].hmd.position.y) / h, 1e-5);
  EXPECT_NEAR(pose.ankle_hs[0].y, j[kLeftAnkle].y / h, 1e-5);
  // The left foot is on the user's left (x < 0 in heading space) and the pelvis faces forward.
  EXPECT_LT(pose.ankle_hs[0].x, 0.f);
  EXPECT_GT(pose.ankle_hs[1].x, 0.f);
  EXPECT_GT(pose.pelvis_forward_hs.z, 0.9f);
  // The tiny character stands still: both feet on the ground, and its last frame ends the clip.
  EXPECT_EQ(pose.contact[0], 1.f);
  EXPECT_EQ(pose.contact[1], 1.f);
  EXPECT_EQ(db.frames_left[std::size_t(db.frame_count - 1)], 0);
}

}  // namespace
}  // namespace embody::motion_db
