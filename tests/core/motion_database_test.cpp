// The motion database: standardisation, clip bookkeeping and the exact box search.
#include <cmath>
#include <random>

#include <embody_test_matchers.h>

#include <embody/core/motion_database.h>

#include "match_test_util.h"

namespace embody::core {
namespace {

constexpr int F = kMatchFeatureCount;

TEST(MotionDatabase, StandardisedFeaturesHaveZeroMeanAndTheGroupWeightAsSpread) {
  MotionDatabaseBuilder builder;
  std::mt19937 rng(7);
  std::normal_distribution<float> normal(3.f, 2.f);
  std::vector<float> raw(200 * F);
  for (float& v : raw) {
    v = normal(rng);
  }
  builder.add_clip(raw, std::vector<MatchPose>(200));
  MatchFeatureWeights weights;
  weights.feet = 2.f;
  const MotionDatabaseStorage storage = builder.build(weights, 60.f);
  const MotionDatabase db = storage.view();
  ASSERT_TRUE(valid(db));
  for (int k = 0; k < F; ++k) {
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < db.frame_count; ++i) {
      sum += db.features[std::size_t(i * F + k)];
      sum2 += double(db.features[std::size_t(i * F + k)]) * db.features[std::size_t(i * F + k)];
    }
    EXPECT_NEAR(sum / 200.0, 0.0, 1e-5);
    EXPECT_NEAR(std::sqrt(sum2 / 200.0), k >= kFeatureFeet ? 2.0 : 1.0, 1e-4);
  }
  // A query standardises like the frames do.
  float query[F];
  standardise_query(db, &raw[5 * F], query);
  EXPECT_LT(frame_cost(db, 5, query), 1e-8f);
}

TEST(MotionDatabase, FramesLeftCountToTheEndOfEachClipAndTinyClipsAreSkipped) {
  MotionDatabaseBuilder builder;
  builder.add_clip(std::vector<float>(3 * F, 0.f), std::vector<MatchPose>(3));
  builder.add_clip(std::vector<float>(F, 0.f), std::vector<MatchPose>(1));  // one frame: skipped
  builder.add_clip(std::vector<float>(2 * F, 0.f), std::vector<MatchPose>(2));
  const MotionDatabaseStorage storage = builder.build({}, 60.f);
  ASSERT_EQ(storage.frames_left, (std::vector<std::int32_t>{2, 1, 0, 1, 0}));
  EXPECT_TRUE(valid(storage.view()));
  EXPECT_FALSE(valid(MotionDatabase{}));
  EXPECT_GT(storage.bytes(), 5 * sizeof(MatchPose));
}

TEST(MotionDatabase, BoxSearchFindsExactlyWhatAScanOfEveryFrameFinds) {
  const MotionDatabaseStorage storage = test::synthetic_database();
  const MotionDatabase db = storage.view();
  ASSERT_TRUE(valid(db));
  std::mt19937 rng(11);
  std::normal_distribution<float> normal(0.f, 1.5f);
  int found = 0;
  for (int trial = 0; trial < 300; ++trial) {
    float query[F];
    if (trial % 2 == 0) {
      // Near a stored frame (the usual case at run time) ...
      const int frame = int(rng() % std::uint32_t(db.frame_count));
      for (int k = 0; k < F; ++k) {
        query[k] = db.features[std::size_t(frame * F + k)] + 0.1f * normal(rng);
      }
    } else {
      // ... or anywhere.
      for (float& q : query) {
        q = normal(rng);
      }
    }
    for (const int min_left : {1, 12}) {
      const MatchResult boxed = search(db, query, min_left);
      const MatchResult scanned = search_brute_force(db, query, min_left);
      ASSERT_EQ(boxed.frame, scanned.frame);
      ASSERT_EQ(boxed.cost, scanned.cost);
      ASSERT_GE(db.frames_left[std::size_t(boxed.frame)], min_left);
      // Nothing beats its own cost.
      EXPECT_EQ(search(db, query, min_left, boxed.cost).frame, -1);
      found += boxed.frame >= 0;
      // The eight best likewise, in order, the first of them the best.
      MatchResult best[kMatchMaxCandidates], scanned_best[kMatchMaxCandidates];
      ASSERT_EQ(search_best(db, query, min_left, 8, best), 8);
      ASSERT_EQ(search_best_brute_force(db, query, min_left, 8, scanned_best), 8);
      EXPECT_EQ(best[0].frame, boxed.frame);
      for (int c = 0; c < 8; ++c) {
        ASSERT_EQ(best[c].frame, scanned_best[c].frame);
        ASSERT_EQ(best[c].cost, scanned_best[c].cost);
        if (c > 0) {
          EXPECT_LE(best[c - 1].cost, best[c].cost);
        }
      }
    }
  }
  EXPECT_EQ(found, 600);
}

}  // namespace
}  // namespace embody::core
