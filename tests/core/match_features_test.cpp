// Motion-matching features: heading space, eye heights, windows that do not depend on the tick
// rate.
#include <cmath>

#include <embody_test_matchers.h>

#include <embody/core/match_features.h>

#include "match_test_util.h"

namespace embody::core {
namespace {

// A user walking at `speed` m/s towards +X (yaw -90°: facing +X) while turning at `yaw_rate`,
// sampled at `hz` for 0.5 s; the features at the end.
std::array<float, kMatchFeatureCount> walking_features(float hz, float speed, float yaw_rate) {
  MatchFeatureHistory history;
  std::array<float, kMatchFeatureCount> out{};
  const int n = int(0.5f * hz);
  for (int i = 0; i <= n; ++i) {
    const float t = float(i) / hz;
    const float yaw = -1.5707963f + yaw_rate * t;
    const glm::quat q = test::yaw_quat(yaw);
    const glm::vec3 hmd{speed * t, 1.6f, 0.f};
    const glm::vec3 heading = hmd_heading(q, glm::vec3(0.f, 0.f, -1.f));
    const glm::vec3 left = hmd + q * glm::vec3(-0.2f, -0.8f, 0.f);
    const glm::vec3 right = hmd + q * glm::vec3(0.2f, -0.8f, 0.f);
    if (i == 0) {
      history.reset(hmd, heading, left, right);
    } else {
      history.push(1.f / hz, hmd, heading, left, right);
    }
    const std::array<glm::vec3, 2> ankles = {hmd + q * glm::vec3(-0.1f, -1.5f, -0.3f),
                                             hmd + q * glm::vec3(0.1f, -1.5f, 0.f)};
    history.features(1.6f, 0.f, ankles, out.data());
  }
  return out;
}

TEST(MatchFeatures, WalkingForwardIsForwardVelocityInEyeHeightsPerSecond) {
  const auto f = walking_features(60.f, 1.6f, 0.f);
  EXPECT_NEAR(f[kFeatureHeadHeight], 1.f, 1e-6f);
  for (const int window : {0, 3}) {
    EXPECT_NEAR(f[kFeatureHeadVelocity + window + 0], 0.f, 1e-4f);  // right
    EXPECT_NEAR(f[kFeatureHeadVelocity + window + 1], 0.f, 1e-4f);  // up
    EXPECT_NEAR(f[kFeatureHeadVelocity + window + 2], 1.f, 1e-3f);  // forward: 1.6 / 1.6
  }
  EXPECT_NEAR(f[kFeatureYawRate], 0.f, 1e-5f);
  // The hands and feet in the heading frame: left hand on the left (x < 0), below the eyes.
  EXPECT_NEAR(f[kFeatureHands + 0], -0.2f / 1.6f, 1e-5f);
  EXPECT_NEAR(f[kFeatureHands + 1], -0.5f, 1e-5f);
  EXPECT_NEAR(f[kFeatureHands + 3], 0.2f / 1.6f, 1e-5f);
  EXPECT_NEAR(f[kFeatureHandVelocity + 2], 1.f, 1e-3f);  // they walk along
  EXPECT_NEAR(f[kFeatureFeet + 0], -0.1f / 1.6f, 1e-5f);
  EXPECT_NEAR(f[kFeatureFeet + 1], 0.3f / 1.6f, 1e-5f);  // the left foot ahead (q's -Z)
}

TEST(MatchFeatures, TurningLeftIsAPositiveYawRateAtEveryTickRate) {
  for (const float hz : {30.f, 60.f, 90.f, 120.f}) {
    const auto f = walking_features(hz, 0.f, 1.f);
    EXPECT_NEAR(f[kFeatureYawRate], 1.f, 0.06f) << hz;
    EXPECT_NEAR(f[kFeatureYawRate + 1], 1.f, 0.06f) << hz;
    // Turning on the spot: the hands swing round to the right seen from the turning heading.
    EXPECT_NEAR(f[kFeatureHeadVelocity + 2], 0.f, 1e-4f) << hz;
  }
}

TEST(MatchFeatures, AFreshHistoryIsStill) {
  MatchFeatureHistory history;
  history.reset({1.f, 1.7f, 2.f}, {0.f, 0.f, -1.f}, {0.8f, 1.f, 2.f}, {1.2f, 1.f, 2.f});
  std::array<float, kMatchFeatureCount> f{};
  history.features(1.7f, 0.f, {glm::vec3(0.9f, 0.1f, 2.f), glm::vec3(1.1f, 0.1f, 2.f)}, f.data());
  for (int k = kFeatureHeadVelocity; k < kFeatureHands; ++k) {
    EXPECT_EQ(f[std::size_t(k)], 0.f) << k;
  }
  for (int k = kFeatureHandVelocity; k < kFeatureFeet; ++k) {
    EXPECT_EQ(f[std::size_t(k)], 0.f) << k;
  }
}

TEST(MatchFeatures, TheHeadingIgnoresPitchAndLookingStraightDown) {
  const glm::quat down = glm::angleAxis(-1.5707963f, glm::vec3(1.f, 0.f, 0.f));  // looks at -Y
  const glm::vec3 h = hmd_heading(down, glm::vec3(1.f, 0.f, 0.f));
  EXPECT_NEAR(h.y, 0.f, 1e-6f);
  EXPECT_NEAR(glm::length(h), 1.f, 1e-5f);
  EXPECT_NEAR(h.z, -1.f, 1e-4f);  // its up vector points forward
}

}  // namespace
}  // namespace embody::core
