// The motion-matching database: standardisation, the search space (principal components), its
// clusters and the search (docs/motion-matching.md, "Search").
#include "embody/core/motion_database.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/type_ptr.hpp>
#include <glm/vec4.hpp>

namespace embody::core {
namespace {

constexpr int F = kMatchFeatureCount;
constexpr int D = kMatchSearchDims;

// Search positions: every kMatchSearchStride-th frame (neighbouring frames of a 60 Hz capture are
// nearly the same pose; a match anywhere in a stride plays on through the rest of it).
int position_count(int frames) {
  return (frames + kMatchSearchStride - 1) / kMatchSearchStride;
}

// Sum of squared differences over the first n values, in index order (the search's block scoring
// keeps the same order, so its costs have the same bits).
float squared_distance(const float* a, const float* b, int n) {
  float sum = 0.f;
  for (int k = 0; k < n; ++k) {
    const float d = a[k] - b[k];
    sum += d * d;
  }
  return sum;
}

// (frame, cost) ranks before r: lower cost, ties to the lower frame.
bool before(int frame, float cost, const MatchResult& r) {
  return cost < r.cost || (cost == r.cost && frame < r.frame);
}

// Keeps `best` (count of k) sorted by before(): inserts (frame, cost) if it beats the worst kept
// and is not kept already (a warm start's frames come round again in the scan).
void keep_best(MatchResult* best, int& count, int k, int frame, float cost) {
  if (count == k && !before(frame, cost, best[k - 1])) {
    return;
  }
  for (int i = 0; i < count; ++i) {
    if (best[i].frame == frame) {
      return;
    }
  }
  int at = count < k ? count++ : k - 1;
  while (at > 0 && before(frame, cost, best[at - 1])) {
    best[at] = best[at - 1];
    --at;
  }
  best[at] = MatchResult{frame, cost};
}

// Adds dimensions [From, To) of sixteen squared distances to `cost`: dimension k of the sixteen
// points is the run of 16 floats at `points + k * stride` (a block's slots, or sixteen cluster
// centres). One dimension at a time across the points, so it vectorises, and each point's sum
// still runs in search_cost's order: the same bits. Constant bounds and four named vec4 sums: the
// compiler keeps the sums in registers (an array of them it stored and reloaded every dimension).
template <int From, int To>
void add_squared_distances(const float* points, std::size_t stride, const float* query,
                           float (&cost)[kMatchBlock]) {
  static_assert(kMatchBlock == 16);
  glm::vec4 s0 = glm::make_vec4(cost), s1 = glm::make_vec4(cost + 4), s2 = glm::make_vec4(cost + 8),
            s3 = glm::make_vec4(cost + 12);
  for (int k = From; k < To; ++k) {
    const glm::vec4 q(query[k]);
    const float* row = points + std::size_t(k) * stride;
    const glm::vec4 d0 = glm::make_vec4(row) - q, d1 = glm::make_vec4(row + 4) - q,
                    d2 = glm::make_vec4(row + 8) - q, d3 = glm::make_vec4(row + 12) - q;
    s0 += d0 * d0;
    s1 += d1 * d1;
    s2 += d2 * d2;
    s3 += d3 * d3;
  }
  for (int j = 0; j < 4; ++j) {
    cost[j] = s0[j];
    cost[4 + j] = s1[j];
    cost[8 + j] = s2[j];
    cost[12 + j] = s3[j];
  }
}

// Whether any slot's (partial) cost is still within `bound` (compares, which vectorise; a running
// minimum would be one chain of dependent instructions).
bool any_within(const float (&cost)[kMatchBlock], float bound) {
  int within = 0;
  for (int j = 0; j < kMatchBlock; ++j) {
    within |= cost[j] <= bound ? 1 : 0;
  }
  return within != 0;
}

// The principal components come largest variance first, so a partial sum over the first few
// dimensions is most of the distance: once every slot of a block is past the bound on the first 4,
// or the first 8, no more dimensions can bring one back (the sums only grow), and the rest of the
// block is skipped.
constexpr int kEarlyDims = 4;
constexpr int kMoreEarlyDims = 8;
static_assert(kMoreEarlyDims < D);

// The costs of block `block`'s slots into `cost`; false, leaving `cost` partial, as soon as every
// slot's partial cost exceeds `bound`.
bool block_costs_below(const MotionDatabase& db, int block, const float* query, float bound,
                       float (&cost)[kMatchBlock]) {
  const float* b = db.search_blocked.data() + std::size_t(block) * D * kMatchBlock;
  for (float& c : cost) {
    c = 0.f;
  }
  add_squared_distances<0, kEarlyDims>(b, kMatchBlock, query, cost);
  if (!any_within(cost, bound)) {
    return false;
  }
  add_squared_distances<kEarlyDims, kMoreEarlyDims>(b, kMatchBlock, query, cost);
  if (!any_within(cost, bound)) {
    return false;
  }
  add_squared_distances<kMoreEarlyDims, D>(b, kMatchBlock, query, cost);
  return true;
}

// A cluster and its centre's distance from the query, nearest first (ties: lower index).
struct ClusterOrder {
  float cost;
  int cluster;
};
bool nearer(const ClusterOrder& a, const ClusterOrder& b) {
  return a.cost < b.cost || (a.cost == b.cost && a.cluster < b.cluster);
}

// The eigenvectors of a symmetric F x F matrix (row-major, double), by cyclic Jacobi rotations;
// returns them as rows of `vectors`, sorted by eigenvalue, largest first, into `values`.
void symmetric_eigen(std::vector<double> a, std::vector<double>& vectors,
                     std::vector<double>& values) {
  std::vector<double> v(F * F, 0.0);
  for (int i = 0; i < F; ++i) {
    v[std::size_t(i * F + i)] = 1.0;
  }
  const auto at = [](std::vector<double>& m, int r, int c) -> double& {
    return m[std::size_t(r * F + c)];
  };
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0.0;
    for (int r = 0; r < F; ++r) {
      for (int c = r + 1; c < F; ++c) {
        off += at(a, r, c) * at(a, r, c);
      }
    }
    if (off < 1e-22) {
      break;
    }
    for (int p = 0; p < F; ++p) {
      for (int q = p + 1; q < F; ++q) {
        const double apq = at(a, p, q);
        if (std::abs(apq) < 1e-300) {
          continue;
        }
        // The rotation that zeroes a[p][q] (Golub and Van Loan, "Matrix Computations", 8.5).
        const double theta = (at(a, q, q) - at(a, p, p)) / (2.0 * apq);
        const double t =
            (theta >= 0.0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0);
        const double s = t * c;
        for (int k = 0; k < F; ++k) {
          const double akp = at(a, k, p), akq = at(a, k, q);
          at(a, k, p) = c * akp - s * akq;
          at(a, k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < F; ++k) {
          const double apk = at(a, p, k), aqk = at(a, q, k);
          at(a, p, k) = c * apk - s * aqk;
          at(a, q, k) = s * apk + c * aqk;
        }
        for (int k = 0; k < F; ++k) {
          const double vkp = at(v, k, p), vkq = at(v, k, q);
          at(v, k, p) = c * vkp - s * vkq;
          at(v, k, q) = s * vkp + c * vkq;
        }
      }
    }
  }
  std::vector<int> order(F);
  for (int i = 0; i < F; ++i) {
    order[std::size_t(i)] = i;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return at(a, x, x) > at(a, y, y); });
  vectors.assign(F * F, 0.0);
  values.assign(F, 0.0);
  for (int r = 0; r < F; ++r) {
    const int col = order[std::size_t(r)];
    values[std::size_t(r)] = at(a, col, col);
    for (int k = 0; k < F; ++k) {
      vectors[std::size_t(r * F + k)] = at(v, k, col);  // column `col` of v is an eigenvector
    }
  }
}

}  // namespace

void add_to(MatchPose& sum, const MatchPose& b) {
  sum.pelvis_hs += b.pelvis_hs;
  sum.pelvis_forward_hs += b.pelvis_forward_hs;
  for (std::size_t i = 0; i < 2; ++i) {
    sum.knee_hs[i] += b.knee_hs[i];
    sum.ankle_hs[i] += b.ankle_hs[i];
    sum.toe_hs[i] += b.toe_hs[i];
  }
}

bool valid(const MotionDatabase& db) {
  const auto n = std::size_t(db.frame_count);
  const int clusters = db.cluster_count();
  if (db.frame_count <= 0 || !std::isfinite(db.frame_rate_hz) || db.frame_rate_hz <= 0.f ||
      db.features.size() != n * F || db.projection.size() != std::size_t(D * F) ||
      db.search_features.size() != n * D || db.feature_offset.size() != std::size_t(F) ||
      db.feature_scale.size() != std::size_t(F) || db.poses.size() != n ||
      db.frames_left.size() != n || clusters < 1 || clusters > kMatchClusters ||
      db.cluster_centres.size() != std::size_t(clusters) * D || db.cluster_blocks.front() != 0) {
    return false;
  }
  const auto blocks = std::size_t(db.cluster_blocks.back());
  if (db.slot_frames.size() != blocks * kMatchBlock ||
      db.search_blocked.size() != blocks * D * kMatchBlock) {
    return false;
  }
  for (int c = 0; c < clusters; ++c) {
    if (db.cluster_blocks[std::size_t(c + 1)] < db.cluster_blocks[std::size_t(c)]) {
      return false;
    }
  }
  for (const std::int32_t frame : db.slot_frames) {
    if (frame < -1 || frame >= db.frame_count) {
      return false;
    }
  }
  return true;
}

void standardise_query(const MotionDatabase& db, const float* raw, float* out) {
  for (int k = 0; k < F; ++k) {
    out[k] = (raw[k] - db.feature_offset[std::size_t(k)]) * db.feature_scale[std::size_t(k)];
  }
}

void project_query(const MotionDatabase& db, const float* standardised, float* out) {
  for (int r = 0; r < D; ++r) {
    const float* axis = db.projection.data() + std::size_t(r) * F;
    float sum = 0.f;
    for (int k = 0; k < F; ++k) {
      sum += axis[k] * standardised[k];
    }
    out[r] = sum;
  }
}

float tracking_cost(const MotionDatabase& db, int frame, const float* query) {
  return squared_distance(db.features.data() + std::size_t(frame) * F, query, kFeatureFeet);
}

float frame_cost(const MotionDatabase& db, int frame, const float* query) {
  return squared_distance(db.features.data() + std::size_t(frame) * F, query, F);
}

float search_cost(const MotionDatabase& db, int frame, const float* projected_query) {
  return squared_distance(db.search_features.data() + std::size_t(frame) * D, projected_query, D);
}

int search_best(const MotionDatabase& db, const float* projected_query, int min_frames_left, int k,
                MatchResult* out, std::span<const int> warm_start, int probe) {
  k = std::clamp(k, 1, kMatchMaxCandidates);
  int count = 0;
  // The warm start's frames first: when the motion goes on as it was they stay candidates, and
  // they bound the cost a block must beat from the first block on.
  for (const int playing : warm_start) {
    const int frame = playing - playing % kMatchSearchStride;  // its search position
    if (frame >= 0 && frame < db.frame_count &&
        db.frames_left[std::size_t(frame)] >= min_frames_left) {
      keep_best(out, count, k, frame, search_cost(db, frame, projected_query));
    }
  }
  // The `probe` clusters whose centres are nearest the query.
  const int clusters = db.cluster_count();
  // Every centre's squared distance, one dimension at a time across the centres (the same sums in
  // the same order as one centre at a time, but independent lanes instead of one long chain of
  // dependent additions).
  float distance[kMatchClusters];
  const float* centres = db.cluster_centres.data();
  int first = 0;
  for (; first + kMatchBlock <= clusters; first += kMatchBlock) {
    float sum[kMatchBlock] = {};
    add_squared_distances<0, D>(centres + first, std::size_t(clusters), projected_query, sum);
    std::copy(sum, sum + kMatchBlock, distance + first);
  }
  for (int c = first; c < clusters; ++c) {  // the last clusters of a database of fewer than 128
    float sum = 0.f;
    for (int dim = 0; dim < D; ++dim) {
      const float d =
          centres[std::size_t(dim) * std::size_t(clusters) + std::size_t(c)] - projected_query[dim];
      sum += d * d;
    }
    distance[c] = sum;
  }
  ClusterOrder order[kMatchClusters];
  for (int c = 0; c < clusters; ++c) {
    order[c] = {distance[c], c};
  }
  probe = std::clamp(probe, 1, clusters);
  std::partial_sort(order, order + probe, order + clusters, nearer);
  for (int i = 0; i < probe; ++i) {
    const int c = order[i].cluster;
    for (int block = db.cluster_blocks[std::size_t(c)];
         block < db.cluster_blocks[std::size_t(c + 1)]; ++block) {
      const float bound = count < k ? std::numeric_limits<float>::infinity() : out[k - 1].cost;
      float cost[kMatchBlock];
      if (!block_costs_below(db, block, projected_query, bound, cost)) {
        continue;
      }
      const std::int32_t* frames = db.slot_frames.data() + std::size_t(block) * kMatchBlock;
      for (int j = 0; j < kMatchBlock; ++j) {
        // A slot past the bound cannot enter the best (the bound only falls within a block): skip
        // it before reading its frames left, a load from anywhere in the database.
        if (cost[j] <= bound && frames[j] >= 0 &&
            db.frames_left[std::size_t(frames[j])] >= min_frames_left) {
          keep_best(out, count, k, frames[j], cost[j]);
        }
      }
    }
  }
  return count;
}

int search_best_brute_force(const MotionDatabase& db, const float* projected_query,
                            int min_frames_left, int k, MatchResult* out) {
  k = std::clamp(k, 1, kMatchMaxCandidates);
  int count = 0;
  for (int frame = 0; frame < db.frame_count; frame += kMatchSearchStride) {
    if (db.frames_left[std::size_t(frame)] >= min_frames_left) {
      keep_best(out, count, k, frame, search_cost(db, frame, projected_query));
    }
  }
  return count;
}

MotionDatabase MotionDatabaseStorage::view() const {
  MotionDatabase db;
  db.frame_count = int(poses.size());
  db.frame_rate_hz = frame_rate_hz;
  db.features = features;
  db.projection = projection;
  db.search_features = search_features;
  db.cluster_centres = cluster_centres;
  db.cluster_blocks = cluster_blocks;
  db.slot_frames = slot_frames;
  db.search_blocked = search_blocked;
  db.feature_offset = feature_offset;
  db.feature_scale = feature_scale;
  db.poses = poses;
  db.frames_left = frames_left;
  db.familiar_cost = familiar_cost;
  db.unfamiliar_cost = unfamiliar_cost;
  db.rest_pose = rest_pose;
  return db;
}

std::size_t MotionDatabaseStorage::bytes() const {
  const std::size_t floats = features.size() + projection.size() + search_features.size() +
                             cluster_centres.size() + search_blocked.size() +
                             feature_offset.size() + feature_scale.size();
  const std::size_t ints = frames_left.size() + cluster_blocks.size() + slot_frames.size();
  return floats * sizeof(float) + poses.size() * sizeof(MatchPose) + ints * sizeof(std::int32_t);
}

void MotionDatabaseBuilder::add_clip(std::span<const float> raw_features,
                                     std::span<const MatchPose> poses, int group) {
  if (poses.size() < 2 || raw_features.size() != poses.size() * F) {
    return;
  }
  if (group < 0) {
    group = next_own_group_--;  // negative ids below -1 never collide with the caller's
  }
  group_.insert(group_.end(), poses.size(), group);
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
  set_search_space(s);
  s.rest_pose = still_pose();
  set_familiarity(s);
  return s;
}

void MotionDatabaseBuilder::set_search_space(MotionDatabaseStorage& s) const {
  // The principal axes of the standardised, weighted features: the kMatchSearchDims of largest
  // variance keep most of the distance between frames, and boxes in few dimensions prune far
  // better than in 25.
  const int frames = int(poses_.size());
  std::vector<double> covariance(F * F, 0.0);
  for (int i = 0; i < frames; ++i) {
    const float* f = s.features.data() + std::size_t(i) * F;
    for (int r = 0; r < F; ++r) {
      for (int c = r; c < F; ++c) {
        covariance[std::size_t(r * F + c)] += double(f[r]) * double(f[c]);
      }
    }
  }
  for (int r = 0; r < F; ++r) {
    for (int c = r; c < F; ++c) {
      const double v = frames > 0 ? covariance[std::size_t(r * F + c)] / frames : 0.0;
      covariance[std::size_t(r * F + c)] = v;
      covariance[std::size_t(c * F + r)] = v;
    }
  }
  std::vector<double> axes, variances;
  symmetric_eigen(covariance, axes, variances);
  double total = 0.0, kept = 0.0;
  for (int r = 0; r < F; ++r) {
    total += std::max(variances[std::size_t(r)], 0.0);
    kept += r < D ? std::max(variances[std::size_t(r)], 0.0) : 0.0;
  }
  s.search_variance_kept = total > 0.0 ? float(kept / total) : 1.f;
  s.projection.resize(D * F);
  for (int i = 0; i < D * F; ++i) {
    s.projection[std::size_t(i)] = float(axes[std::size_t(i)]);
  }
  s.search_features.resize(std::size_t(frames) * D);
  const MotionDatabase partial = s.view();  // projection and features are in place
  for (int i = 0; i < frames; ++i) {
    project_query(partial, s.features.data() + std::size_t(i) * F,
                  s.search_features.data() + std::size_t(i) * D);
  }
  set_clusters(s);
}

void MotionDatabaseBuilder::set_clusters(MotionDatabaseStorage& s) const {
  // Lloyd's k-means over the search positions, started from positions evenly spaced through the
  // database (deterministic: the same database gives the same clusters on every machine).
  constexpr int kIterations = 20;
  const int positions = position_count(int(poses_.size()));
  const int clusters = std::clamp(positions, 1, kMatchClusters);
  const auto position = [&](int p) {
    return s.search_features.data() + std::size_t(p) * kMatchSearchStride * D;
  };
  std::vector<double> centres(std::size_t(clusters) * D);
  for (int c = 0; c < clusters; ++c) {
    const int p = int((long long)(c)*positions / clusters);
    std::copy(position(p), position(p) + D, centres.begin() + std::ptrdiff_t(c) * D);
  }
  std::vector<int> assigned(std::size_t(positions), 0);
  std::vector<double> sums;
  std::vector<int> members;
  for (int iteration = 0; iteration < kIterations; ++iteration) {
    for (int p = 0; p < positions; ++p) {
      double best = std::numeric_limits<double>::infinity();
      for (int c = 0; c < clusters; ++c) {
        double d2 = 0.0;
        for (int k = 0; k < D; ++k) {
          const double d = double(position(p)[k]) - centres[std::size_t(c * D + k)];
          d2 += d * d;
        }
        if (d2 < best) {
          best = d2;
          assigned[std::size_t(p)] = c;
        }
      }
    }
    sums.assign(centres.size(), 0.0);
    members.assign(std::size_t(clusters), 0);
    for (int p = 0; p < positions; ++p) {
      const int c = assigned[std::size_t(p)];
      ++members[std::size_t(c)];
      for (int k = 0; k < D; ++k) {
        sums[std::size_t(c * D + k)] += position(p)[k];
      }
    }
    for (int c = 0; c < clusters; ++c) {
      if (members[std::size_t(c)] > 0) {  // an emptied cluster keeps its centre
        for (int k = 0; k < D; ++k) {
          centres[std::size_t(c * D + k)] =
              sums[std::size_t(c * D + k)] / double(members[std::size_t(c)]);
        }
      }
    }
  }
  // Dimension-major (search_best scores every centre one dimension at a time, vectorised).
  s.cluster_centres.assign(std::size_t(clusters) * D, 0.f);
  for (int c = 0; c < clusters; ++c) {
    for (int k = 0; k < D; ++k) {
      s.cluster_centres[std::size_t(k * clusters + c)] = float(centres[std::size_t(c * D + k)]);
    }
  }
  s.cluster_blocks.assign(std::size_t(clusters) + 1, 0);
  for (int c = 0; c < clusters; ++c) {
    const int blocks = (members[std::size_t(c)] + kMatchBlock - 1) / kMatchBlock;
    s.cluster_blocks[std::size_t(c + 1)] = s.cluster_blocks[std::size_t(c)] + blocks;
  }
  const auto slots = std::size_t(s.cluster_blocks.back()) * kMatchBlock;
  s.slot_frames.assign(slots, -1);
  s.search_blocked.assign(slots * D, 0.f);
  std::vector<int> filled(std::size_t(clusters), 0);
  for (int p = 0; p < positions; ++p) {  // in frame order inside each cluster
    const int c = assigned[std::size_t(p)];
    const int slot = s.cluster_blocks[std::size_t(c)] * kMatchBlock + filled[std::size_t(c)]++;
    const std::size_t block = std::size_t(slot / kMatchBlock) * D * kMatchBlock;
    s.slot_frames[std::size_t(slot)] = p * kMatchSearchStride;
    for (int k = 0; k < D; ++k) {
      s.search_blocked[block + std::size_t(k * kMatchBlock + slot % kMatchBlock)] = position(p)[k];
    }
  }
}

MatchPose MotionDatabaseBuilder::still_pose() const {
  MatchPose sum{};
  sum.pelvis_forward_hs = glm::vec3(0.f);
  int count = 0;
  for (std::size_t i = 0; i < poses_.size(); ++i) {
    const float* raw = raw_.data() + i * F;
    const float vx = raw[kFeatureHeadVelocity + 3], vz = raw[kFeatureHeadVelocity + 5];
    const MatchPose& p = poses_[i];
    if (p.contact[0] < 0.5f || p.contact[1] < 0.5f ||
        vx * vx + vz * vz > kMatchStillSpeed * kMatchStillSpeed) {
      continue;
    }
    add_to(sum, p);
    ++count;
  }
  MatchPose rest{};
  if (count == 0) {
    return rest;  // nobody stood still: the zero pose (a database of motion only)
  }
  const float inv = 1.f / float(count);
  rest.pelvis_hs = sum.pelvis_hs * inv;
  const glm::vec3 f{sum.pelvis_forward_hs.x, 0.f, sum.pelvis_forward_hs.z};
  const float length = std::sqrt(f.x * f.x + f.z * f.z);
  rest.pelvis_forward_hs = length > 1e-6f ? f / length : glm::vec3(0.f, 0.f, 1.f);
  for (std::size_t s = 0; s < 2; ++s) {
    rest.knee_hs[s] = sum.knee_hs[s] * inv;
    rest.ankle_hs[s] = sum.ankle_hs[s] * inv;
    rest.toe_hs[s] = sum.toe_hs[s] * inv;
    rest.contact[s] = 1.f;
  }
  return rest;
}

void MotionDatabaseBuilder::set_familiarity(MotionDatabaseStorage& s) const {
  // Every kFamiliaritySampleStride-th frame is a query against every frame of the other groups
  // (brute force: start-up code, a few hundred million multiply-adds for a database of 20,000).
  constexpr int kFamiliaritySampleStride = 8;
  const MotionDatabase db = s.view();
  std::vector<float> nearest;
  for (int q = 0; q < db.frame_count; q += kFamiliaritySampleStride) {
    const float* query = db.features.data() + std::size_t(q) * F;
    float best = std::numeric_limits<float>::infinity();
    for (int i = 0; i < db.frame_count; ++i) {
      if (group_[std::size_t(i)] != group_[std::size_t(q)]) {
        best = std::min(best, tracking_cost(db, i, query));
      }
    }
    if (std::isfinite(best)) {
      nearest.push_back(best);
    }
  }
  if (nearest.empty()) {
    return;  // one group only: every match is trusted (familiar 0, unfamiliar infinite)
  }
  std::sort(nearest.begin(), nearest.end());
  const auto quantile = [&](float q) {
    return nearest[std::min(nearest.size() - 1, std::size_t(q * float(nearest.size())))];
  };
  s.familiar_cost = quantile(kMatchFamiliarQuantile);
  s.unfamiliar_cost =
      std::max(quantile(kMatchUnfamiliarQuantile), s.familiar_cost * 1.0001f + 1e-6f);
}

}  // namespace embody::core
