// The motion-matching database: standardisation, bounding boxes and the exact search
// (docs/motion-matching.md, "Search").
#include "embody/core/motion_database.h"

#include <algorithm>
#include <cmath>

namespace embody::core {
namespace {

constexpr int F = kMatchFeatureCount;

std::size_t box_count(int frames, int box) {
  return std::size_t((frames + box - 1) / box);
}

// Squared distance from a query to the nearest point of a box: a lower bound of the cost of
// every frame inside it.
float box_cost(const float* query, const float* lo, const float* hi) {
  float sum = 0.f;
  for (int k = 0; k < F; ++k) {
    const float below = lo[k] - query[k];
    const float above = query[k] - hi[k];
    const float d = std::max(std::max(below, above), 0.f);
    sum += d * d;
  }
  return sum;
}

void fill_boxes(const std::vector<float>& features, int frames, int box, std::vector<float>& lo,
                std::vector<float>& hi) {
  const std::size_t boxes = box_count(frames, box);
  lo.assign(boxes * F, std::numeric_limits<float>::infinity());
  hi.assign(boxes * F, -std::numeric_limits<float>::infinity());
  for (int i = 0; i < frames; ++i) {
    const std::size_t b = std::size_t(i / box);
    for (int k = 0; k < F; ++k) {
      const float v = features[std::size_t(i) * F + std::size_t(k)];
      lo[b * F + std::size_t(k)] = std::min(lo[b * F + std::size_t(k)], v);
      hi[b * F + std::size_t(k)] = std::max(hi[b * F + std::size_t(k)], v);
    }
  }
}

// Keeps `best` (count of k) sorted by cost, ties by lower frame: inserts (frame, cost) if it
// beats the worst kept.
void keep_best(MatchResult* best, int& count, int k, int frame, float cost) {
  if (count == k && !(cost < best[k - 1].cost)) {
    return;
  }
  int at = count < k ? count++ : k - 1;
  while (at > 0 && cost < best[at - 1].cost) {
    best[at] = best[at - 1];
    --at;
  }
  best[at] = MatchResult{frame, cost};
}

// The costs of the kMatchSmallBox frames of block `block` (blocked layout), each summed over the
// features in frame_cost's order.
void block_costs(const MotionDatabase& db, int block, const float* query,
                 float (&cost)[kMatchSmallBox]) {
  const float* b = db.features_blocked.data() + std::size_t(block) * F * kMatchSmallBox;
  for (float& c : cost) {
    c = 0.f;
  }
  for (int k = 0; k < F; ++k) {
    const float q = query[k];
    const float* row = b + k * kMatchSmallBox;
    for (int j = 0; j < kMatchSmallBox; ++j) {
      const float d = row[j] - q;
      cost[j] += d * d;
    }
  }
}

}  // namespace

bool valid(const MotionDatabase& db) {
  const auto n = std::size_t(db.frame_count);
  const std::size_t small = box_count(db.frame_count, kMatchSmallBox) * F;
  const std::size_t large = box_count(db.frame_count, kMatchLargeBox) * F;
  return db.frame_count > 0 && std::isfinite(db.frame_rate_hz) && db.frame_rate_hz > 0.f &&
         db.features.size() == n * F &&
         db.features_blocked.size() ==
             box_count(db.frame_count, kMatchSmallBox) * F * std::size_t(kMatchSmallBox) &&
         db.feature_offset.size() == std::size_t(F) && db.feature_scale.size() == std::size_t(F) &&
         db.poses.size() == n && db.frames_left.size() == n && db.small_min.size() == small &&
         db.small_max.size() == small && db.large_min.size() == large &&
         db.large_max.size() == large;
}

void standardise_query(const MotionDatabase& db, const float* raw, float* out) {
  for (int k = 0; k < F; ++k) {
    out[k] = (raw[k] - db.feature_offset[std::size_t(k)]) * db.feature_scale[std::size_t(k)];
  }
}

float frame_cost(const MotionDatabase& db, int frame, const float* query) {
  const float* f = db.features.data() + std::size_t(frame) * F;
  float sum = 0.f;
  for (int k = 0; k < F; ++k) {
    const float d = f[k] - query[k];
    sum += d * d;
  }
  return sum;
}

MatchResult search(const MotionDatabase& db, const float* query, int min_frames_left,
                   float cost_to_beat) {
  MatchResult best;
  best.cost = cost_to_beat;
  for (int large = 0; large * kMatchLargeBox < db.frame_count; ++large) {
    const std::size_t lb = std::size_t(large) * F;
    if (box_cost(query, &db.large_min[lb], &db.large_max[lb]) >= best.cost) {
      continue;
    }
    const int small_end = std::min((large + 1) * kMatchLargeBox, db.frame_count);
    for (int first = large * kMatchLargeBox; first < small_end; first += kMatchSmallBox) {
      const std::size_t sb = std::size_t(first / kMatchSmallBox) * F;
      if (box_cost(query, &db.small_min[sb], &db.small_max[sb]) >= best.cost) {
        continue;
      }
      float cost[kMatchSmallBox];
      block_costs(db, first / kMatchSmallBox, query, cost);
      const int end = std::min(first + kMatchSmallBox, db.frame_count);
      for (int i = first; i < end; ++i) {
        if (db.frames_left[std::size_t(i)] >= min_frames_left && cost[i - first] < best.cost) {
          best.cost = cost[i - first];
          best.frame = i;
        }
      }
    }
  }
  if (best.frame < 0) {
    best.cost = std::numeric_limits<float>::infinity();
  }
  return best;
}

int search_best(const MotionDatabase& db, const float* query, int min_frames_left, int k,
                MatchResult* out) {
  k = std::clamp(k, 1, kMatchMaxCandidates);
  int count = 0;
  const auto bound = [&] {
    return count < k ? std::numeric_limits<float>::infinity() : out[k - 1].cost;
  };
  for (int large = 0; large * kMatchLargeBox < db.frame_count; ++large) {
    const std::size_t lb = std::size_t(large) * F;
    if (box_cost(query, &db.large_min[lb], &db.large_max[lb]) >= bound()) {
      continue;
    }
    const int small_end = std::min((large + 1) * kMatchLargeBox, db.frame_count);
    for (int first = large * kMatchLargeBox; first < small_end; first += kMatchSmallBox) {
      const std::size_t sb = std::size_t(first / kMatchSmallBox) * F;
      if (box_cost(query, &db.small_min[sb], &db.small_max[sb]) >= bound()) {
        continue;
      }
      float cost[kMatchSmallBox];
      block_costs(db, first / kMatchSmallBox, query, cost);
      const int end = std::min(first + kMatchSmallBox, db.frame_count);
      for (int i = first; i < end; ++i) {
        if (db.frames_left[std::size_t(i)] >= min_frames_left) {
          keep_best(out, count, k, i, cost[i - first]);
        }
      }
    }
  }
  return count;
}

int search_best_brute_force(const MotionDatabase& db, const float* query, int min_frames_left,
                            int k, MatchResult* out) {
  k = std::clamp(k, 1, kMatchMaxCandidates);
  int count = 0;
  for (int i = 0; i < db.frame_count; ++i) {
    if (db.frames_left[std::size_t(i)] >= min_frames_left) {
      keep_best(out, count, k, i, frame_cost(db, i, query));
    }
  }
  return count;
}

MatchResult search_brute_force(const MotionDatabase& db, const float* query, int min_frames_left,
                               float cost_to_beat) {
  MatchResult best;
  best.cost = cost_to_beat;
  for (int i = 0; i < db.frame_count; ++i) {
    if (db.frames_left[std::size_t(i)] < min_frames_left) {
      continue;
    }
    const float cost = frame_cost(db, i, query);
    if (cost < best.cost) {
      best.cost = cost;
      best.frame = i;
    }
  }
  if (best.frame < 0) {
    best.cost = std::numeric_limits<float>::infinity();
  }
  return best;
}

MotionDatabase MotionDatabaseStorage::view() const {
  MotionDatabase db;
  db.frame_count = int(poses.size());
  db.frame_rate_hz = frame_rate_hz;
  db.features = features;
  db.features_blocked = features_blocked;
  db.feature_offset = feature_offset;
  db.feature_scale = feature_scale;
  db.poses = poses;
  db.frames_left = frames_left;
  db.small_min = small_min;
  db.small_max = small_max;
  db.large_min = large_min;
  db.large_max = large_max;
  return db;
}

std::size_t MotionDatabaseStorage::bytes() const {
  const std::size_t floats = features.size() + features_blocked.size() + feature_offset.size() +
                             feature_scale.size() + small_min.size() + small_max.size() +
                             large_min.size() + large_max.size();
  return floats * sizeof(float) + poses.size() * sizeof(MatchPose) +
         frames_left.size() * sizeof(std::int32_t);
}

void MotionDatabaseBuilder::add_clip(std::span<const float> raw_features,
                                     std::span<const MatchPose> poses) {
  if (poses.size() < 2 || raw_features.size() != poses.size() * F) {
    return;
  }
  raw_.insert(raw_.end(), raw_features.begin(), raw_features.end());
  poses_.insert(poses_.end(), poses.begin(), poses.end());
  const auto n = std::int32_t(poses.size());
  for (std::int32_t i = 0; i < n; ++i) {
    frames_left_.push_back(n - 1 - i);
  }
}

MotionDatabaseStorage MotionDatabaseBuilder::build(const MatchFeatureWeights& weights,
                                                   float frame_rate_hz) const {
  MotionDatabaseStorage s;
  s.frame_rate_hz = frame_rate_hz;
  s.poses = poses_;
  s.frames_left = frames_left_;
  const int frames = int(poses_.size());
  std::array<float, F> group_weight{};
  for (int k = 0; k < F; ++k) {
    group_weight[std::size_t(k)] = k < kFeatureHeadVelocity   ? weights.head_height
                                   : k < kFeatureYawRate      ? weights.head_velocity
                                   : k < kFeatureHands        ? weights.yaw_rate
                                   : k < kFeatureHandVelocity ? weights.hands
                                   : k < kFeatureFeet         ? weights.hand_velocity
                                                              : weights.feet;
  }
  s.feature_offset.assign(F, 0.f);
  s.feature_scale.assign(F, 1.f);
  for (int k = 0; k < F; ++k) {
    // Mean and standard deviation in double: the sums run over tens of thousands of frames.
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < frames; ++i) {
      const double v = raw_[std::size_t(i) * F + std::size_t(k)];
      sum += v;
      sum2 += v * v;
    }
    const double mean = frames > 0 ? sum / frames : 0.0;
    const double variance = frames > 0 ? std::max(sum2 / frames - mean * mean, 0.0) : 0.0;
    const double sd = std::sqrt(variance);
    s.feature_offset[std::size_t(k)] = float(mean);
    s.feature_scale[std::size_t(k)] =
        float(double(group_weight[std::size_t(k)]) / (sd > 1e-6 ? sd : 1.0));
  }
  s.features.resize(raw_.size());
  for (int i = 0; i < frames; ++i) {
    for (int k = 0; k < F; ++k) {
      const std::size_t at = std::size_t(i) * F + std::size_t(k);
      s.features[at] =
          (raw_[at] - s.feature_offset[std::size_t(k)]) * s.feature_scale[std::size_t(k)];
    }
  }
  s.features_blocked.assign(box_count(frames, kMatchSmallBox) * F * kMatchSmallBox, 0.f);
  for (int i = 0; i < frames; ++i) {
    const std::size_t block = std::size_t(i / kMatchSmallBox) * F * kMatchSmallBox;
    for (int k = 0; k < F; ++k) {
      s.features_blocked[block + std::size_t(k * kMatchSmallBox + i % kMatchSmallBox)] =
          s.features[std::size_t(i) * F + std::size_t(k)];
    }
  }
  fill_boxes(s.features, frames, kMatchSmallBox, s.small_min, s.small_max);
  fill_boxes(s.features, frames, kMatchLargeBox, s.large_min, s.large_max);
  return s;
}

}  // namespace embody::core
