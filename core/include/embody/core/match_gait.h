// The match gait: a lower body drawn from captured motion (motion matching; Clavet, GDC 2016;
// Holden et al., "Learned Motion Matching", 2020). docs/motion-matching.md describes it.
//
// Every `match_search_interval_s` (and whenever a played clip ends) it searches the database
// for the `match_candidates` frames whose features best match what the headset shows now and the
// avatar's feet, and plays each on from there between searches; the pose is their mean (from a
// few minutes of capture one frame is a noisy guess, the mean of a few is a better one). A jump to
// another frame is inertialized: the difference between the old and the new pose decays with a
// half-life instead of popping. A foot half the candidates have on the ground is planted where it
// is and held there (the legs' IK reaches it: no sliding) until they all lift it
// (match_foot_down), it drifts too far from where they have it, or the paper's balance test says
// the body has left its support (Algorithm 1's θ > trigger with both feet planted), which releases
// the foot farther from its captured spot; a released foot catches up on an arc through the air.
// The hips stand between the matched pelvis and the trunk's own target (BodySolver). Everything is
// scaled by the avatar's standing eye height and turned to the HMD's heading.
//
// One per avatar (BodySolver owns it); the database is shared. step() never allocates.
#pragma once

#include <array>
#include <cstdint>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "embody/core/match_features.h"
#include "embody/core/motion_database.h"

namespace embody::core {

struct SolverParams;

// What the gait gives the limbs this tick, world space, metres.
struct MatchGaitOutput {
  glm::vec3 pelvis_ws{0.f};                     // the hip joints' midpoint
  glm::vec3 pelvis_forward_ws{0.f, 0.f, -1.f};  // unit horizontal
  std::array<glm::vec3, 2> knee_ws{};           // by side: the captured knees (IK poles)
  std::array<glm::vec3, 2> ankle_ws{};          // the ankle joints' targets
  std::array<glm::vec3, 2> toe_ws{};            // the toe joints (the feet's direction)
  std::array<bool, 2> planted{};                // the foot is held where it was put down
  std::array<bool, 2> lifted{};                 // this tick the foot was released
  std::array<bool, 2> landed{};                 // this tick the foot was planted
};

// Whether a foot is on the ground this tick, by the candidates' vote: a released foot comes down
// once at least half of them have it down; a planted one goes up only once a share
// `release_share` of them (more than half) have it up. `down_share`: the share of the candidates
// with the foot down, in [0, 1]; `release_share` in [0.5, 1] (SolverParams::match_release_share).
bool match_foot_down(bool planted, float down_share, float release_share);

// The search phase (for BodySolver::set_match_search_phase) of the `index`-th of many avatars,
// spread over the ticks of one search interval: (index mod n) / n, n = the interval in ticks of
// `tick_s` seconds (at least 1).
float match_search_phase(int index, float search_interval_s, float tick_s);

class MatchGait {
 public:
  // Starts over: a still history at the standing pose, feet at `ankles_ws`, no frame yet (the
  // first step() searches). `eye_height_m` is the avatar's standing eye height above `ground_y_m`.
  // `search_phase_s`: the first search's interval ends this much early, so avatars reset on one
  // tick need not all search on the same later ticks (0 by default).
  void reset(float eye_height_m, float ground_y_m, const glm::vec3& hmd_ws,
             const glm::quat& hmd_orientation_ws, const glm::vec3& left_wrist_ws,
             const glm::vec3& right_wrist_ws, const std::array<glm::vec3, 2>& ankles_ws,
             float search_phase_s = 0.f);

  // One tick. `imbalanced` is the balance test of the previous tick (θ > trigger).
  void step(const MotionDatabase& db, const SolverParams& params, float dt_s,
            const glm::vec3& hmd_ws, const glm::quat& hmd_orientation_ws,
            const glm::vec3& left_wrist_ws, const glm::vec3& right_wrist_ws, bool imbalanced,
            MatchGaitOutput& out);

  // The best candidate's frame being played (-1: none), and how many candidates play.
  int frame() const { return count_ > 0 ? frames_[0] : -1; }
  int candidates() const { return count_; }
  std::uint32_t searches() const { return searches_; }  // searches since reset
  std::uint32_t jumps() const { return jumps_; }        // searches that moved to another frame
  // How far the match is trusted now, in [0, 1] (0: the standing fallback pose).
  float trust() const { return trust_; }

 private:
  struct FootLock {
    bool locked = false;
    glm::vec3 lock_ws{0.f};        // the planted ankle
    glm::vec3 lock_toe_ws{0.f};    // and its toe: a planted foot neither slides nor turns
    glm::vec3 offset_ws{0.f};      // released foot: its distance from the captured one, decaying
    float swing_left_s = 0.f;      // released by a guard: stays in the air at least this long
    float gap_at_release_m = 0.f;  // released foot: the horizontal gap it had to cover, metres
  };

  // Lifts a planted foot towards `target_ws`, to stay in the air at least `swing_s`.
  static void release(FootLock& foot, const glm::vec3& target_ws, float swing_s);

  // The played frames, interpolated, averaged.
  MatchPose source_pose(const MotionDatabase& db) const;

  MatchFeatureHistory history_{};
  float eye_height_m_ = 1.f;
  float ground_y_m_ = 0.f;
  glm::vec3 heading_ws_{0.f, 0.f, -1.f};
  std::array<int, kMatchMaxCandidates> frames_{-1};  // [0, count_): the played frames
  int count_ = 0;
  float fraction_ = 0.f;  // between each frame and the next frame of its clip, in [0, 1)
  float since_search_s_ = 0.f;
  bool search_due_ = true;
  float search_phase_s_ = 0.f;  // given to the first search (reset's search_phase_s)
  MatchPose offset_{
      glm::vec3(0.f),
      glm::vec3(0.f)};  // inertialization: old pose - new pose at the last jump, decaying
  std::array<glm::vec3, 2> ankles_ws_{};  // last output (the feet's features)
  std::array<FootLock, 2> feet_{};
  float trust_ = 1.f;         // smoothed towards trust_target_
  float trust_target_ = 1.f;  // the last search's familiarity
  std::uint32_t searches_ = 0;
  std::uint32_t jumps_ = 0;
};

}  // namespace embody::core
