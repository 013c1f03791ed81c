// Gait: the third stage of BodySolver::step, the rule gait. It owns the feet and decides when and
// where they step:
//
// - the paper's Algorithms 1-5 (seed()): the balance test picks the dynamic foot (Alg. 1), Check
//   Distance picks which foot moves or resets both (Alg. 2), the step target reflects the static
//   foot through Q (Alg. 3), the foot follows a quadratic Bézier (Alg. 4), and Reset Foot glides
//   it back to neutral (Alg. 5), also on a tracking loss (§2.4.2);
// - [embody] the predictive gait (gait_step_duration_s > 0) instead of Algorithms 1-3: a planted
//   foot steps when it falls behind its spot beside the moving pelvis, timed by the head bob and
//   locked to the hand swing when those are on (gait_timing.h).
//
// The match gait (match_gait.h) is the other gait; BodySolver runs one of the two. Under the match
// gait the feet here only mirror its output (follow_match), so that the rules resume from where
// the feet are if the database is detached.
//
//   Gait gait;
//   gait.reset(body, hips_ws, heading_ws);                         // at calibration
//   gait.track_rhythm(params, dt_s, frame, first_tick);            // every tick, first
//   gait.advance(params, dt_s, frame, hips_ws, events);            // steps and resets move on
//   ... the trunk and the limbs pose the body on gait.feet() ...
//   gait.decide(params, balance, frame, hips_ws, hips_heading_ws, events);  // new steps
//
// Never allocates; the same inputs give the same bits.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include <glm/vec3.hpp>

#include "embody/core/balance.h"
#include "embody/core/gait_timing.h"
#include "embody/core/match_gait.h"
#include "embody/core/solver_params.h"
#include "embody/core/tracking_filter.h"

namespace embody::core {

// docs/conventions.md foot states: 0 planted, 1 stepping, 2 resetting.
enum class FootState : std::uint8_t { planted = 0, stepping = 1, resetting = 2 };

enum class StepEventKind : std::uint8_t {
  step_started = 0,   // the foot left the ground towards target_ws (Algorithm 4 begins)
  step_landed = 1,    // the foot reached target_ws and is planted
  reset_started = 2,  // Algorithm 5 began: control disabled for reset_duration_s
  reset_ended = 3,    // Algorithm 5 ended: the foot is planted at its neutral position
};
std::string_view to_string(StepEventKind kind);

struct StepEvent {
  Foot foot = Foot::left;
  StepEventKind kind = StepEventKind::step_started;
  glm::vec3 position_ws{0.f};  // the foot's ground point when the event happened
  glm::vec3 target_ws{0.f};    // the step's target (= position_ws for landings and reset ends)
};

// At most two events per foot per tick (a landing and a reset, or a start and a landing).
inline constexpr int kMaxStepEvents = 8;

// Where a tick's events go: the caller's list (SolveOutput::events) and its count.
class StepEventSink {
 public:
  StepEventSink(std::span<StepEvent, kMaxStepEvents> events, std::uint8_t& count)
      : events_(events), count_(count) {}
  // Appends an event; a full list drops it (cannot happen: see kMaxStepEvents).
  void push(Foot foot, StepEventKind kind, const glm::vec3& position_ws,
            const glm::vec3& target_ws);

 private:
  std::span<StepEvent, kMaxStepEvents> events_;
  std::uint8_t& count_;
};

// The calibrated legs the gait reads.
struct GaitBody {
  float ground_y_m = 0.f;                     // the floor's height, world space
  float stance_half_width_m = 0.f;            // a foot's neutral spot beside the pelvis, metres
  std::array<glm::vec3, 2> hip_joint_ls{};    // the hip joints in the pelvis' frame, by side
  std::array<float, 2> ankle_above_sole_m{};  // the ankle joint's height above the sole, by side
  float leg_m = 0.f;                          // thigh + shank, metres
};

// One foot of the gait. Headings are unit horizontal vectors, where the foot's +Z (its toes)
// points in world space.
struct GaitFoot {
  FootState state = FootState::planted;
  glm::vec3 position_ws{0.f};  // ground point under the ankle
  glm::vec3 start_ws{0.f};     // P0 of the step, or start of the reset
  glm::vec3 apex_ws{0.f};      // P1 of the step
  glm::vec3 target_ws{0.f};    // P2 of the step, or neutral position of the reset
  glm::vec3 heading_ws{0.f, 0.f, 1.f};
  glm::vec3 start_heading_ws{0.f, 0.f, 1.f};
  glm::vec3 target_heading_ws{0.f, 0.f, 1.f};
  float t = 0.f;          // Bézier parameter, or reset progress, in [0, 1]
  float elapsed_s = 0.f;  // time since the step or reset began
  // Alg. 4: |P0P2| (the modifier is computed per tick from it); [embody] predictive gait: 1 / the
  // step's duration, set at its start.
  float speed_modifier = 1.f;
};

class Gait {
 public:
  // Both feet planted at their neutral spots beside the pelvis at `hips_ws`, facing `heading_ws`.
  void reset(const GaitBody& body, const glm::vec3& hips_ws, const glm::vec3& heading_ws);

  // The timing of this tick, before any foot moves: the head bob, the hand swing and the phase
  // lock's clocks, the turn check's low-passed heading. Runs under the match gait too, so that the
  // rules resume in time if the database is detached.
  void track_rhythm(const SolverParams& params, float dt_s, const TrackedFrame& frame,
                    bool first_tick);
  // Advances the stepping and resetting feet (Alg. 4, 5); on a tracking loss starts both feet's
  // reset (§2.4.2); counts the landing cooldown down. `hips_ws` is the pelvis before this tick's
  // trunk stage (a reset glides towards its neutral spot beside it).
  void advance(const SolverParams& params, float dt_s, const TrackedFrame& frame,
               const glm::vec3& hips_ws, StepEventSink& events);
  // [match] The feet where the match gait puts them (planted or stepping), with its lift-offs and
  // landings as events; the landing cooldown counts down as in advance().
  void follow_match(const MatchGaitOutput& match, float dt_s, StepEventSink& events);
  // [embody] settle_on_first_tick: the planted feet move under the pelvis where the first tick
  // puts it.
  void settle(const glm::vec3& hips_ws, const glm::vec3& heading_ws);
  // [embody] The pelvis' heading: hips_yaw_feet_weight of the way from the body's to the feet's
  // mean heading (the body's when that weight is 0, or when the feet face more than 120° away).
  glm::vec3 pelvis_heading_ws(const SolverParams& params, const glm::vec3& body_heading_ws) const;
  // New steps from the posed body's balance: the predictive gait when gait_step_duration_s > 0,
  // else Algorithms 1-3 (and the [embody] stance-width and turn-in-place rules). Never starts a
  // step while a foot is moving or the cooldown runs: one foot is always on the ground.
  void decide(const SolverParams& params, const BalanceState& balance, const TrackedFrame& frame,
              const glm::vec3& hips_ws, const glm::vec3& hips_heading_ws, StepEventSink& events);

  const std::array<GaitFoot, 2>& feet() const { return feet_; }
  const GaitFoot& foot(Foot which) const { return feet_[int(which)]; }
  // The centre of pressure: the feet's midpoint (§2.2).
  glm::vec3 cop_ws() const { return 0.5f * (feet_[0].position_ws + feet_[1].position_ws); }
  float cooldown_s() const { return cooldown_s_; }
  const HeadBob& head_bob() const { return bob_; }
  const HandSwing& hand_swing() const { return hands_; }

 private:
  // [embody] The gait phase locked to the hand swing: `handled` (a lift-off started, or a foot is
  // still in the air), `waiting` (locked, no lift-off due: the distance trigger is only a widened
  // backstop) or `unlocked` (the distance trigger decides as without the lock).
  enum class GaitLock : std::uint8_t { unlocked, waiting, handled };

  glm::vec3 neutral_foot_ws(Foot foot, const glm::vec3& hips_ws, const glm::vec3& heading_ws) const;
  void start_step(const SolverParams& params, Foot foot, const glm::vec3& target_ws,
                  const glm::vec3& hips_ws, StepEventSink& events);
  void start_reset(Foot foot, const glm::vec3& hips_ws, const glm::vec3& heading_ws,
                   StepEventSink& events);
  void balance_rules(const SolverParams& params, const BalanceState& balance,
                     const glm::vec3& heading_ws, const glm::vec3& hips_ws, StepEventSink& events);
  void predictive_gait(const SolverParams& params, const TrackedFrame& frame,
                       const glm::vec3& hips_ws, const glm::vec3& hips_heading_ws,
                       StepEventSink& events);
  GaitLock phase_locked_gait(const SolverParams& params, const TrackedFrame& frame,
                             const glm::vec3& hips_ws, StepEventSink& events);
  bool lock_is_on(const SolverParams& params, const TrackedFrame& frame) const;
  void hand_swing_beat(const SolverParams& params, const TrackedFrame& frame,
                       const glm::vec3& hips_ws);
  void follow_step_period(float interval_s);
  void retarget_step(const SolverParams& params, int foot, float land_in_s,
                     const TrackedFrame& frame, const glm::vec3& hips_ws);
  glm::vec3 landing_target(const SolverParams& params, int foot, float landing_in_s,
                           const TrackedFrame& frame, const glm::vec3& hips_ws) const;

  GaitBody body_{};
  std::array<GaitFoot, 2> feet_{};
  float cooldown_s_ = 0.f;         // [embody] no step starts until this is 0 (step_cooldown_s)
  std::uint8_t last_stepped_ = 1;  // the foot that stepped last (alternation)
  // [embody] The low-passed heading of the turn-in-place check (turn_heading_tau_s).
  glm::vec3 turn_heading_ws_{0.f, 0.f, -1.f};
  HeadBob bob_{};      // [embody] gait_bob_*
  HandSwing hands_{};  // [embody] gait_hand_*
  // [embody] The gait phase locked to the hand swing.
  float lock_period_s_ = 0.55f;   // estimated step period (a typical walk's until two beats)
  float lock_next_lift_s_ = 0.f;  // time until the scheduled lift-off (when lock_scheduled_)
  bool lock_scheduled_ = false;
  std::uint8_t lock_next_foot_ = 0;        // the foot of the next scheduled lift-off
  std::uint8_t lock_regular_peaks_ = 0;    // beats in a row whose interval matched the one before
  float lock_since_event_s_ = 10.f;        // time since the beat the lock last used (long ago)
  float lock_previous_interval_s_ = 10.f;  // the interval of the beat before
};

}  // namespace embody::core
