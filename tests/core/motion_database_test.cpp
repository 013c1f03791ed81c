// The motion database: standardisation, clip bookkeeping and the clustered search.
#include <cmath>
#include <cstdio>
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

// A query near a stored frame (the usual case at run time) or anywhere, projected.
void random_query(const MotionDatabase& db, std::mt19937& rng, bool near, int& near_frame,
                  float (&projected)[kMatchSearchDims]) {
  std::normal_distribution<float> normal(0.f, 1.5f);
  float query[F];
  near_frame = int(rng() % std::uint32_t(db.frame_count));
  for (int k = 0; k < F; ++k) {
    query[k] =
        near ? db.features[std::size_t(near_frame * F + k)] + 0.1f * normal(rng) : normal(rng);
  }
  project_query(db, query, projected);
}

TEST(MotionDatabase, SearchingEveryClusterFindsExactlyWhatAScanOfEverySearchPositionFinds) {
  const MotionDatabaseStorage storage = test::synthetic_database();
  const MotionDatabase db = storage.view();
  ASSERT_TRUE(valid(db));
  ASSERT_GT(db.cluster_count(), kMatchProbeClusters);
  std::mt19937 rng(11);
  int compared = 0;
  for (int trial = 0; trial < 300; ++trial) {
    int near_frame = 0;
    float projected[kMatchSearchDims];
    random_query(db, rng, trial % 2 == 0, near_frame, projected);
    for (const int min_left : {1, 12}) {
      for (const int k : {1, 8}) {
        MatchResult best[kMatchMaxCandidates], scanned[kMatchMaxCandidates];
        ASSERT_EQ(search_best(db, projected, min_left, k, best, {}, db.cluster_count()), k);
        ASSERT_EQ(search_best_brute_force(db, projected, min_left, k, scanned), k);
        // A warm start (frames "playing", some not searchable, one repeated) changes nothing.
        const int warm[] = {near_frame, near_frame + 1, near_frame, db.frame_count - 1};
        MatchResult warmed[kMatchMaxCandidates];
        ASSERT_EQ(search_best(db, projected, min_left, k, warmed, warm, db.cluster_count()), k);
        for (int c = 0; c < k; ++c) {
          ASSERT_EQ(best[c].frame, scanned[c].frame);
          ASSERT_EQ(best[c].cost, scanned[c].cost);
          ASSERT_EQ(warmed[c].frame, scanned[c].frame);
          ASSERT_EQ(warmed[c].cost, scanned[c].cost);
          ASSERT_EQ(best[c].frame % kMatchSearchStride, 0);
          ASSERT_GE(db.frames_left[std::size_t(best[c].frame)], min_left);
          if (c > 0) {
            EXPECT_LE(best[c - 1].cost, best[c].cost);
          }
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 1200);
}

TEST(MotionDatabase, EverySearchPositionIsInExactlyOneClusterWithItsFeatures) {
  const MotionDatabaseStorage storage = test::synthetic_database();
  const MotionDatabase db = storage.view();
  std::vector<int> seen(std::size_t(db.frame_count), 0);
  for (int c = 0; c < db.cluster_count(); ++c) {
    for (int slot = db.cluster_blocks[std::size_t(c)] * kMatchBlock;
         slot < db.cluster_blocks[std::size_t(c + 1)] * kMatchBlock; ++slot) {
      const int frame = db.slot_frames[std::size_t(slot)];
      if (frame < 0) {
        continue;  // padding
      }
      ++seen[std::size_t(frame)];
      // The blocked copy holds the frame's projected features.
      const std::size_t block = std::size_t(slot / kMatchBlock) * kMatchSearchDims * kMatchBlock;
      for (int k = 0; k < kMatchSearchDims; ++k) {
        ASSERT_EQ(db.search_blocked[block + std::size_t(k * kMatchBlock + slot % kMatchBlock)],
                  db.search_features[std::size_t(frame * kMatchSearchDims + k)]);
      }
    }
  }
  for (int frame = 0; frame < db.frame_count; ++frame) {
    EXPECT_EQ(seen[std::size_t(frame)], frame % kMatchSearchStride == 0 ? 1 : 0) << frame;
  }
}

TEST(MotionDatabase, SearchingTheNearestClustersFindsNearlyTheBestAndScoresItExactly) {
  const MotionDatabaseStorage storage = test::synthetic_database();
  const MotionDatabase db = storage.view();
  std::mt19937 rng(5);
  int exact_best = 0, kept = 0;
  double worst_ratio = 1.0;
  constexpr int kTrials = 200;
  for (int trial = 0; trial < kTrials; ++trial) {
    int near_frame = 0;
    float projected[kMatchSearchDims];
    random_query(db, rng, /*near=*/true, near_frame, projected);
    MatchResult found[kMatchMaxCandidates], scanned[kMatchMaxCandidates];
    ASSERT_EQ(search_best(db, projected, 1, 8, found), 8);
    ASSERT_EQ(search_best_brute_force(db, projected, 1, 8, scanned), 8);
    exact_best += found[0].frame == scanned[0].frame;
    for (int c = 0; c < 8; ++c) {
      // Every candidate is a real search position, scored with its exact cost ...
      ASSERT_EQ(found[c].cost, search_cost(db, found[c].frame, projected));
      // ... and one of the true best eight more often than not.
      for (const MatchResult& s : scanned) {
        kept += s.frame == found[c].frame;
      }
    }
    worst_ratio = std::max(worst_ratio, double(found[7].cost) / double(scanned[7].cost));
  }
  EXPECT_GE(exact_best, kTrials * 9 / 10);
  EXPECT_GE(kept, kTrials * 8 * 3 / 4);
  EXPECT_LT(worst_ratio, 2.0);
  std::printf(
      "nearest %d of %d clusters: best found %d / %d, top-8 kept %d / %d, "
      "worst 8th-cost ratio %.2f\n",
      kMatchProbeClusters, db.cluster_count(), exact_best, kTrials, kept, kTrials * 8, worst_ratio);
}

TEST(MotionDatabase, TheSearchSpaceIsOrthonormalAndKeepsMostOfTheDistance) {
  const MotionDatabaseStorage storage = test::synthetic_database();
  const MotionDatabase db = storage.view();
  for (int r = 0; r < kMatchSearchDims; ++r) {
    for (int c = 0; c < kMatchSearchDims; ++c) {
      float dot = 0.f;
      for (int k = 0; k < F; ++k) {
        dot += db.projection[std::size_t(r * F + k)] * db.projection[std::size_t(c * F + k)];
      }
      EXPECT_NEAR(dot, r == c ? 1.f : 0.f, 1e-4f) << r << "," << c;
    }
  }
  // The projected distance never exceeds the full one (a projection), and on the database's own
  // frames keeps what the kept variance says.
  EXPECT_GT(storage.search_variance_kept, 0.9f);
  EXPECT_LE(storage.search_variance_kept, 1.f);
  for (int i = 0; i + 7 < db.frame_count; i += 97) {
    float projected[kMatchSearchDims];
    project_query(db, &db.features[std::size_t((i + 7) * F)], projected);
    EXPECT_LE(search_cost(db, i, projected),
              frame_cost(db, i, &db.features[std::size_t((i + 7) * F)]) * 1.0001f + 1e-5f);
  }
}

TEST(MotionDatabase, TwoSubjectsGiveAFiniteFamiliarityScaleAndAStandingRestPose) {
  const MotionDatabaseStorage storage = test::two_subject_database();
  const MotionDatabase db = storage.view();
  ASSERT_TRUE(valid(db));
  EXPECT_TRUE(std::isfinite(db.unfamiliar_cost));
  EXPECT_GT(db.unfamiliar_cost, db.familiar_cost);
  // The rest pose (the standing frames' mean) has both feet down, the pelvis below the head and
  // the left foot on the left.
  EXPECT_EQ(db.rest_pose.contact[0], 1.f);
  EXPECT_EQ(db.rest_pose.contact[1], 1.f);
  EXPECT_LT(db.rest_pose.pelvis_hs.y, -0.3f);
  EXPECT_LT(db.rest_pose.ankle_hs[0].x, db.rest_pose.ankle_hs[1].x);
  // One subject alone has no scale: every match is trusted.
  MotionDatabaseBuilder one_subject;
  test::add_synthetic_clip(test::synthetic_walk(0.f, 0.f, 2.f), one_subject, 0.f, 7);
  test::add_synthetic_clip(test::synthetic_walk(1.2f, 0.f, 2.f), one_subject, 1.2f, 7);
  EXPECT_FALSE(std::isfinite(one_subject.build({}, 60.f).unfamiliar_cost));
}

TEST(MotionDatabase, AddingPosesSumsEveryPositionAndDirectionButNotTheContacts) {
  MatchPose sum;
  sum.pelvis_hs = {1.f, 2.f, 3.f};
  sum.contact = {1.f, 0.f};
  MatchPose b;
  b.pelvis_hs = {0.5f, -1.f, 0.25f};
  b.pelvis_forward_hs = {1.f, 0.f, 0.f};
  b.knee_hs = {glm::vec3(0.1f), glm::vec3(0.2f)};
  b.ankle_hs = {glm::vec3(0.3f), glm::vec3(0.4f)};
  b.toe_hs = {glm::vec3(0.5f), glm::vec3(0.6f)};
  b.contact = {1.f, 1.f};
  add_to(sum, b);
  EXPECT_EQ(sum.pelvis_hs, glm::vec3(1.5f, 1.f, 3.25f));
  EXPECT_EQ(sum.pelvis_forward_hs, glm::vec3(1.f, 0.f, 1.f));  // (0, 0, 1) + (1, 0, 0)
  EXPECT_EQ(sum.knee_hs[1], glm::vec3(0.2f));
  EXPECT_EQ(sum.ankle_hs[0], glm::vec3(0.3f));
  EXPECT_EQ(sum.toe_hs[1], glm::vec3(0.6f));
  EXPECT_EQ(sum.contact[0], 1.f);  // votes are counted by their caller, not summed here
  EXPECT_EQ(sum.contact[1], 0.f);
}

}  // namespace
}  // namespace embody::core
