// The demo bots' clips: the bundled mocap read by embody_mocap (core/mocap), as device poses.
#include "sim/demo_bots.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

namespace embody::server {
namespace {

const std::string kWalk = std::string(EMBODY_MOCAP_DIR) + "/cc_006_01_walk.bvh";

TEST(DemoBots, AWalkClipBecomesAHeadsetAtEyeHeightWithGripsBelowIt) {
  DemoBots::Clip clip;
  std::string error;
  ASSERT_TRUE(DemoBots::load_clip(kWalk, clip, error)) << error;
  ASSERT_GT(clip.position_ws.size(), 60u);  // several seconds at 60 Hz
  ASSERT_EQ(clip.position_ws.size(), clip.orientation_ws.size());
  glm::vec3 mean(0.f);
  for (std::size_t t = 0; t < clip.position_ws.size(); ++t) {
    const auto& p = clip.position_ws[t];
    // Eyes of a standing adult, the controllers' grips at hip height, within arm's reach.
    EXPECT_GT(p[0].y, 1.4f);
    EXPECT_LT(p[0].y, 1.9f);
    for (int hand = 1; hand <= 2; ++hand) {
      EXPECT_LT(p[hand].y, p[0].y - 0.3f);
      EXPECT_LT(glm::length(p[hand] - p[0]), 1.0f);
      EXPECT_NEAR(glm::length(clip.orientation_ws[t][hand]), 1.f, 1e-5f);
    }
    mean += glm::vec3(p[0].x, 0.f, p[0].z);
  }
  mean /= static_cast<float>(clip.position_ws.size());
  EXPECT_LT(glm::length(mean), 1e-3f);  // centred on the HMD's mean ground point
  // The walk goes somewhere: first and last HMD positions are metres apart.
  EXPECT_GT(glm::length(clip.position_ws.back()[0] - clip.position_ws.front()[0]), 2.f);
}

TEST(DemoBots, AMissingOrBrokenFileIsNamedInTheError) {
  DemoBots::Clip clip;
  std::string error;
  EXPECT_FALSE(DemoBots::load_clip("/nonexistent/clip.bvh", clip, error));
  EXPECT_NE(error.find("/nonexistent/clip.bvh"), std::string::npos) << error;
}

}  // namespace
}  // namespace embody::server
