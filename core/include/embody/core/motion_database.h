// The motion-matching database: captured frames of the lower body, each with the features a
// headset sees at that moment, flat arrays searched by the match gait (docs/motion-matching.md).
//
// One database per process, built once at start-up and shared read-only by every avatar
// (BodySolver::set_motion_database takes a pointer; the solver never copies or frees it). The
// runtime view (MotionDatabase) is a set of spans into storage the caller owns; search() and
// frame_cost() never allocate. MotionDatabaseBuilder turns per-clip raw frames into that storage
// (standardisation, weights, the search space and its clusters): start-up code, it allocates.
//
// Units and spaces: every length is a fraction of the captured subject's standing eye height
// (the runtime multiplies by the avatar's), so one database fits avatars of any size; times are
// seconds; the "heading space" (_hs) of a frame is the HMD's heading on the ground at that frame:
// +X the user's right, +Y up, +Z forward (where the HMD looks, flattened), origin under the HMD
// for x and z.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

namespace embody::core {

// The query's layout (match_features.h fills it; the builder and the runtime share that code):
// the first index of each group; heading space, fractions of eye height, per second, rad/s.
inline constexpr int kFeatureHeadHeight = 0;     // 1: HMD height above the floor
inline constexpr int kFeatureHeadVelocity = 1;   // 6: HMD velocity over the last 0.1 s, 0.2 s
inline constexpr int kFeatureYawRate = 7;        // 2: heading's turn rate over 0.1 s, 0.2 s
inline constexpr int kFeatureHands = 9;          // 6: left, right wrist relative to the HMD
inline constexpr int kFeatureHandVelocity = 15;  // 6: their velocities over 0.1 s
inline constexpr int kFeatureFeet = 21;          // 4: left, right ankle x, z relative to the HMD
inline constexpr int kMatchFeatureCount = 25;

// One captured frame of the lower body, body-local and size-free (see the file comment).
struct MatchPose {
  // The hip joints' midpoint relative to the HMD (x, y, z all relative).
  glm::vec3 pelvis_hs{0.f};
  // The pelvis' forward on the ground: a unit horizontal vector (y = 0).
  glm::vec3 pelvis_forward_hs{0.f, 0.f, 1.f};
  // Knee, ankle and toe joints by side (0 left, 1 right): x and z relative to the HMD, y above the
  // floor.
  std::array<glm::vec3, 2> knee_hs{};
  std::array<glm::vec3, 2> ankle_hs{};
  std::array<glm::vec3, 2> toe_hs{};
  // 1 while that foot is on the ground (contact as the evaluation detects it), else 0.
  std::array<float, 2> contact{};
};

// sum += b field by field, every position and direction (not the contacts: they are votes, not
// offsets). The mean pose of the database's still frames and of the match gait's candidates.
void add_to(MatchPose& sum, const MatchPose& b);

// The search space: the features' first kMatchSearchDims principal components (of the
// standardised, weighted features over the database), searched at every kMatchSearchStride-th
// frame (a "search position"). The positions are grouped into kMatchClusters clusters (k-means in
// the search space, an inverted file as in FAISS's IVF index); a search scores the positions of
// the kMatchProbeClusters clusters whose centres are nearest the query. Inside a cluster the
// positions are stored by block of kMatchBlock, dimension-major, so one dimension of a block is
// one run of memory and the scoring vectorises across positions.
inline constexpr int kMatchSearchDims = 16;
inline constexpr int kMatchSearchStride = 2;
inline constexpr int kMatchClusters = 128;
inline constexpr int kMatchProbeClusters = 6;
inline constexpr int kMatchBlock = 16;

// The read-only runtime view. Frames of one clip are consecutive; frames_left[i] is how many
// frames of its clip follow frame i (0 at a clip's last frame).
struct MotionDatabase {
  int frame_count = 0;
  float frame_rate_hz = 60.f;
  // frame_count x kMatchFeatureCount, standardised and weighted: (raw - offset) * scale.
  std::span<const float> features;
  // kMatchSearchDims x kMatchFeatureCount: the principal axes (unit rows), largest variance first.
  std::span<const float> projection;
  // frame_count x kMatchSearchDims: every frame's features projected on them.
  std::span<const float> search_features;
  // The clusters: their centres dimension-major (kMatchSearchDims rows of cluster_count(): centre
  // c's dimension k at [k * cluster_count() + c]); cluster c's positions fill blocks
  // [cluster_blocks[c], cluster_blocks[c + 1]) (cluster_count() + 1 offsets).
  std::span<const float> cluster_centres;
  std::span<const std::int32_t> cluster_blocks;
  // Per block of kMatchBlock slots: each slot's frame (-1: padding at a cluster's end), and the
  // slots' projected features dimension-major ([block][dim][slot], padding zero). Each sum keeps
  // search_cost's order, so a scored slot's cost has the same bits as search_cost's.
  std::span<const std::int32_t> slot_frames;
  std::span<const float> search_blocked;
  std::span<const float> feature_offset;  // kMatchFeatureCount: the raw mean
  std::span<const float> feature_scale;   // kMatchFeatureCount: weight / standard deviation
  std::span<const MatchPose> poses;       // frame_count
  std::span<const std::int32_t> frames_left;
  // The match's familiarity scale: the tracking cost (tracking_cost) at or below which a match is
  // trusted fully, and at or above which not at all. From the database itself: quantiles of the
  // cost of each sampled frame's nearest frame of another group (another subject), so "familiar"
  // means as close as the capture of one person is to another's.
  float familiar_cost = 0.f;
  float unfamiliar_cost = std::numeric_limits<float>::infinity();
  // The lower body standing still: the mean of the frames with both feet down and the head slower
  // than kMatchStillSpeed (the fallback pose of an unfamiliar motion).
  MatchPose rest_pose{};

  int cluster_count() const { return int(cluster_blocks.size()) - 1; }
};

// Head speed below which a frame counts as standing still (eye heights / s, over 0.2 s).
inline constexpr float kMatchStillSpeed = 0.05f;
// Quantiles of the cross-group nearest tracking cost that define familiar_cost / unfamiliar_cost.
inline constexpr float kMatchFamiliarQuantile = 0.3f;
inline constexpr float kMatchUnfamiliarQuantile = 0.7f;

// Structural checks: sizes agree, frame_count > 0, finite rate. Cheap; the solver's calibrate
// refuses a database that fails them.
bool valid(const MotionDatabase& db);

// Standardises a raw query (kMatchFeatureCount values) into `out` with the database's offset and
// scale.
void standardise_query(const MotionDatabase& db, const float* raw, float* out);

// Squared distance between a standardised query and frame `frame`'s features.
float frame_cost(const MotionDatabase& db, int frame, const float* query);
// The same over the tracking features only (the first kFeatureFeet: what the headset and
// controllers show, not the avatar's feet): how familiar what the user does is to the database.
float tracking_cost(const MotionDatabase& db, int frame, const float* query);

// A standardised query (kMatchFeatureCount) into the search space (kMatchSearchDims values).
void project_query(const MotionDatabase& db, const float* standardised, float* out);
// Squared distance in the search space between a projected query and frame `frame`.
float search_cost(const MotionDatabase& db, int frame, const float* projected_query);

struct MatchResult {
  int frame = -1;
  float cost = std::numeric_limits<float>::infinity();  // search_cost
};

// The `k` search positions (at most kMatchMaxCandidates) of lowest search cost among those with
// at least `min_frames_left` frames of their clip after them (a match must have something to
// play), best first (ties: lower frame), into `out`; returns how many it found (fewer when fewer
// are searchable). Approximate: it scores the positions of the `probe` clusters nearest the
// query (all clusters: exact) and the `warm_start` frames (the ones playing: a motion that goes on
// as it was keeps its candidates). Never allocates.
inline constexpr int kMatchMaxCandidates = 8;
int search_best(const MotionDatabase& db, const float* projected_query, int min_frames_left, int k,
                MatchResult* out, std::span<const int> warm_start = {},
                int probe = kMatchProbeClusters);
// The same by scanning every search position: the reference the tests hold search_best to.
int search_best_brute_force(const MotionDatabase& db, const float* projected_query,
                            int min_frames_left, int k, MatchResult* out);

// Relative weights of the feature groups, applied after standardisation (each feature of a group
// is multiplied by the group's weight, so a group's share of the distance grows with its square).
struct MatchFeatureWeights {
  float head_height = 1.f;
  float head_velocity = 1.f;  // the six head velocity features (0.1 and 0.2 s)
  float yaw_rate = 1.f;
  float hands = 1.f;          // hands relative to the head
  float hand_velocity = 1.f;  // their velocities
  float feet = 1.f;           // the avatar's current feet relative to the head
};

// The database's own storage; view() is valid while the storage lives and is not modified.
struct MotionDatabaseStorage {
  float frame_rate_hz = 60.f;
  std::vector<float> features, projection, search_features, cluster_centres, search_blocked,
      feature_offset, feature_scale;
  std::vector<std::int32_t> cluster_blocks, slot_frames;
  std::vector<MatchPose> poses;
  std::vector<std::int32_t> frames_left;
  float familiar_cost = 0.f;
  float unfamiliar_cost = std::numeric_limits<float>::infinity();
  MatchPose rest_pose{};
  float search_variance_kept = 1.f;  // share of the features' variance the search space keeps

  MotionDatabase view() const;
  std::size_t bytes() const;  // heap memory held, for the docs' memory figure
};

// Collects clips of raw frames (features as match_features.h computes them, unstandardised), then
// builds the storage. Start-up code: allocates.
class MotionDatabaseBuilder {
 public:
  // `raw_features` holds poses.size() x kMatchFeatureCount values. Clips of fewer than two frames
  // are skipped. `group` names who was captured (clips of one subject share it; -1: a group of
  // its own): the familiarity scale compares each group's frames with the others'.
  void add_clip(std::span<const float> raw_features, std::span<const MatchPose> poses,
                int group = -1);
  int frame_count() const { return int(poses_.size()); }
  // Standardises each feature by its mean and standard deviation over every frame (a constant
  // feature keeps scale = its weight), applies the group weights and builds the search space and
  // its clusters.
  MotionDatabaseStorage build(const MatchFeatureWeights& weights, float frame_rate_hz) const;

 private:
  std::vector<float> raw_;
  std::vector<MatchPose> poses_;
  std::vector<std::int32_t> frames_left_;
  void set_search_space(MotionDatabaseStorage& s) const;
  void set_clusters(MotionDatabaseStorage& s) const;
  MatchPose still_pose() const;
  void set_familiarity(MotionDatabaseStorage& s) const;

  std::vector<std::int32_t> group_;  // per frame
  int next_own_group_ = -2;          // groups given to clips added with group -1
};

}  // namespace embody::core
