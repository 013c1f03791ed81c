// Gait timing: when a walking body's steps fall, read from the upper body. Two detectors that the
// rule gait (gait.h) reads, both [embody] (the paper times its steps by the balance test alone):
//
// - HeadBob: a walking head is lowest just after a heel strike, so a minimum of the HMD's height
//   after a real fall is a gait event; the trailing foot lifts gait_bob_delay_s later.
// - HandSwing: walking arms swing against the legs, so each extreme of the hands' fore-aft
//   separation names the foot that lands next and, from the time since the one before, the step
//   period.
//
// Neither moves a foot: the gait decides what a beat means. Both are plain state updated once a
// tick; they never allocate.
//
//   HeadBob bob;    bob.update(params, dt_s, frame, first_tick);    if (bob.step_due()) ...
//   HandSwing hands; hands.update(params, dt_s, frame, first_tick); if (hands.beat()) ...
#pragma once

#include <cstdint>

#include "embody/core/solver_params.h"
#include "embody/core/tracking_filter.h"

namespace embody::core {

// A running peak-and-trough detector with hysteresis: an extreme is confirmed once the signal has
// come back `hysteresis` from it, so its own time is known (its age then). Then it looks for the
// opposite extreme, starting with a maximum.
struct ExtremeDetector {
  struct Confirmed {
    bool found = false;
    float value = 0.f;  // the extreme's value
    float age_s = 0.f;  // how long ago it was, seconds
    bool maximum = false;
  };
  float value = 0.f;  // the running extreme
  float age_s = 0.f;  // time since it, seconds
  bool seeking_max = true;
  Confirmed update(float sample, float dt_s, float hysteresis);
};

// The head bob's minima (SolverParams::gait_bob_*). update() only when gait_bob_min_m > 0.
class HeadBob {
 public:
  // A minimum closer than this to the one before is no step of a walk (faster than 3.3 steps/s:
  // the bob of a nod or a jog on the spot), seconds.
  static constexpr float kMinIntervalS = 0.3f;
  // The bob period is capped at this: a longer time between minima is a pause, not a slow step.
  static constexpr float kMaxPeriodS = 0.8f;
  // A step due at a minimum may still start this long after its time (a foot was still moving),
  // then it is forgotten, seconds.
  static constexpr float kLateS = 0.3f;
  // The bob times the steps only within this long of its last minimum, seconds.
  static constexpr float kRecentS = 1.f;
  // Only an HMD moving faster than this on the ground bobs from walking (m/s); standing, the
  // head's ups and downs are nods.
  static constexpr float kMinSpeedMps = 0.25f;
  // Time constant of the low-pass on the HMD's vertical velocity, seconds: 3 ticks at 60 Hz,
  // enough to keep tracking noise from making a minimum, short against a 0.5 s step.
  static constexpr float kVelocityTauS = 0.05f;

  // One tick: the HMD's height and horizontal velocity from `frame`. On the first tick after
  // calibration the vertical velocity is taken as 0.
  void update(const SolverParams& params, float dt_s, const TrackedFrame& frame, bool first_tick);
  // A bob-timed step is due now: its lift-off time has come, at most kLateS ago.
  bool step_due() const { return pending_s_ >= -kLateS && pending_s_ <= 0.f; }
  // The last minimum was less than kRecentS ago: the head bobs from walking.
  bool recent() const { return since_min_s_ < kRecentS; }
  // The due step started (or cannot): forget it.
  void consume() { pending_s_ = -1.f; }
  float pending_s() const { return pending_s_; }  // >= 0: until the lift-off; < 0 past it
  float period_s() const { return period_s_; }    // the last time between minima, seconds

 private:
  float prev_y_ = 0.f;
  float velocity_ = 0.f;      // low-passed vertical HMD velocity, m/s
  float peak_y_ = 0.f;        // highest HMD height since the last minimum
  float since_min_s_ = 10.f;  // time since the last minimum (long ago at calibration)
  float period_s_ = 0.55f;    // a typical walking step until the first two minima
  float pending_s_ = -1.f;    // >= 0: a bob-timed step starts when this reaches 0
};

// The hands' swing (SolverParams::gait_hand_*). update() every tick.
class HandSwing {
 public:
  // One tick. Looks for extremes only with gait_hand_swing_min_m > 0 and both controllers
  // tracked; beat() is false on every other tick.
  void update(const SolverParams& params, float dt_s, const TrackedFrame& frame, bool first_tick);
  // This tick confirmed an extreme at least gait_hand_swing_min_m from the one before, while
  // walking (filtered HMD speed >= gait_lock_min_speed_mps).
  bool beat() const { return beat_interval_s_ > 0.f; }
  float beat_interval_s() const { return beat_interval_s_; }  // since the extreme before, > 0
  std::uint8_t landing_foot() const { return beat_foot_; }    // opposite the forward hand
  float since_extreme_s() const { return since_extreme_s_; }  // the last confirmed extreme's age

 private:
  float centre_m_ = 0.f;          // low-passed fore-aft hand separation
  ExtremeDetector extremes_{};    // extremes of the separation about its centre
  float previous_m_ = 0.f;        // the last confirmed extreme before it
  float since_extreme_s_ = 10.f;  // time since the last confirmed extreme (the true one)
  float beat_interval_s_ = 0.f;   // > 0 on the tick a counted extreme is confirmed
  std::uint8_t beat_foot_ = 0;    // the foot that lands after it
};

}  // namespace embody::core
