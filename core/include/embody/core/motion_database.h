// The motion-matching database: captured frames of the lower body, each with the features a
// headset sees at that moment, flat arrays searched by the match gait (docs/motion-matching.md).
//
// One database per process, built once at start-up and shared read-only by every avatar
// (BodySolver::set_motion_database takes a pointer; the solver never copies or frees it). The
// runtime view (MotionDatabase) is a set of spans into storage the caller owns; search() and
// frame_cost() never allocate. MotionDatabaseBuilder turns per-clip raw frames into that storage
// (standardisation, weights, bounding boxes): start-up code, it allocates.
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

// Frames per bounding box of the two-level search structure (Holden's "AABB" acceleration for
// motion matching: consecutive frames are close in feature space, so a box of 16 is tight).
inline constexpr int kMatchSmallBox = 16;
inline constexpr int kMatchLargeBox = 64;

// The read-only runtime view. Frames of one clip are consecutive; frames_left[i] is how many
// frames of its clip follow frame i (0 at a clip's last frame).
struct MotionDatabase {
  int frame_count = 0;
  float frame_rate_hz = 60.f;
  // frame_count x kMatchFeatureCount, standardised and weighted: (raw - offset) * scale.
  std::span<const float> features;
  // The same values by block of kMatchSmallBox frames, feature-major inside a block
  // ([block][feature][frame in block], the last block padded with zeros): the search's layout, in
  // which one feature of 16 frames is one run of memory, so the compiler vectorises across
  // frames while each frame's sum keeps frame_cost's order (the same bits).
  std::span<const float> features_blocked;
  std::span<const float> feature_offset;  // kMatchFeatureCount: the raw mean
  std::span<const float> feature_scale;   // kMatchFeatureCount: weight / standard deviation
  std::span<const MatchPose> poses;       // frame_count
  std::span<const std::int32_t> frames_left;
  // Bounding boxes of features over blocks of kMatchSmallBox / kMatchLargeBox frames
  // (ceil(frame_count / box) x kMatchFeatureCount each; blocks may straddle clips).
  std::span<const float> small_min, small_max, large_min, large_max;
};

// Structural checks: sizes agree, frame_count > 0, finite rate. Cheap; the solver's calibrate
// refuses a database that fails them.
bool valid(const MotionDatabase& db);

// Standardises a raw query (kMatchFeatureCount values) into `out` with the database's offset and
// scale.
void standardise_query(const MotionDatabase& db, const float* raw, float* out);

// Squared distance between a standardised query and frame `frame`'s features.
float frame_cost(const MotionDatabase& db, int frame, const float* query);

struct MatchResult {
  int frame = -1;  // -1: nothing searchable beat `cost_to_beat`
  float cost = std::numeric_limits<float>::infinity();
};

// The frame with the lowest cost among frames with at least `min_frames_left` frames of their
// clip after them (a match must have something to play), or none cheaper than `cost_to_beat`.
// Exact (the boxes only skip frames that cannot win); ties go to the lower index. Never
// allocates.
MatchResult search(const MotionDatabase& db, const float* query, int min_frames_left,
                   float cost_to_beat = std::numeric_limits<float>::infinity());
// The `k` lowest-cost frames (at most kMatchMaxCandidates), best first, into `out`; returns how
// many it found (fewer when fewer frames are searchable). Exact, like search().
inline constexpr int kMatchMaxCandidates = 8;
int search_best(const MotionDatabase& db, const float* query, int min_frames_left, int k,
                MatchResult* out);
// The same by scanning every frame: the reference the tests hold search() to.
MatchResult search_brute_force(const MotionDatabase& db, const float* query, int min_frames_left,
                               float cost_to_beat = std::numeric_limits<float>::infinity());
int search_best_brute_force(const MotionDatabase& db, const float* query, int min_frames_left,
                            int k, MatchResult* out);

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
  std::vector<float> features, features_blocked, feature_offset, feature_scale;
  std::vector<MatchPose> poses;
  std::vector<std::int32_t> frames_left;
  std::vector<float> small_min, small_max, large_min, large_max;

  MotionDatabase view() const;
  std::size_t bytes() const;  // heap memory held, for the docs' memory figure
};

// Collects clips of raw frames (features as match_features.h computes them, unstandardised), then
// builds the storage. Start-up code: allocates.
class MotionDatabaseBuilder {
 public:
  // `raw_features` holds poses.size() x kMatchFeatureCount values. Clips of fewer than two frames
  // are skipped.
  void add_clip(std::span<const float> raw_features, std::span<const MatchPose> poses);
  int frame_count() const { return int(poses_.size()); }
  // Standardises each feature by its mean and standard deviation over every frame (a constant
  // feature keeps scale = its weight), applies the group weights and builds the boxes.
  MotionDatabaseStorage build(const MatchFeatureWeights& weights, float frame_rate_hz) const;

 private:
  std::vector<float> raw_;
  std::vector<MatchPose> poses_;
  std::vector<std::int32_t> frames_left_;
};

}  // namespace embody::core
