// Gait timing from the upper body: the head bob's minima and the hands' swing.
#include "embody/core/gait_timing.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "heading.h"

namespace embody::core {

ExtremeDetector::Confirmed ExtremeDetector::update(float sample, float dt_s, float hysteresis) {
  age_s += dt_s;
  if (seeking_max ? sample >= value : sample <= value) {
    value = sample;
    age_s = 0.f;
    return {};
  }
  if ((seeking_max ? value - sample : sample - value) < hysteresis) {
    return {};
  }
  const Confirmed confirmed{true, value, age_s, seeking_max};
  seeking_max = !seeking_max;
  value = sample;
  age_s = 0.f;
  return confirmed;
}

void HeadBob::update(const SolverParams& params, float dt_s, const TrackedFrame& frame,
                     bool first_tick) {
  // A minimum of the HMD height after a real fall is a gait event: the vertical velocity,
  // low-passed, crosses zero upwards.
  const float y = frame.hmd.position_ws.y;
  const float vy = first_tick ? 0.f : (y - prev_y_) / dt_s;
  prev_y_ = y;
  const float previous = velocity_;
  velocity_ += (vy - velocity_) * (dt_s / (kVelocityTauS + dt_s));
  since_min_s_ += dt_s;
  peak_y_ = std::max(peak_y_, y);
  if (pending_s_ >= 0.f) {
    pending_s_ -= dt_s;
    if (pending_s_ < -kLateS) {
      pending_s_ = -1.f;  // missed (a foot was still moving): forget it
    }
  }
  if (previous < 0.f && velocity_ >= 0.f && since_min_s_ > kMinIntervalS &&
      peak_y_ - y >= params.gait_bob_min_m && glm::length(frame.hmd_velocity_ws) > kMinSpeedMps) {
    pending_s_ = params.gait_bob_delay_s;
    period_s_ = std::min(since_min_s_, kMaxPeriodS);
    since_min_s_ = 0.f;
    peak_y_ = y;
  }
}

void HandSwing::update(const SolverParams& params, float dt_s, const TrackedFrame& frame,
                       bool first_tick) {
  beat_interval_s_ = 0.f;
  if (!(params.gait_hand_swing_min_m > 0.f) || (frame.valid_mask & kLeftValid) == 0 ||
      (frame.valid_mask & kRightValid) == 0) {
    return;
  }
  // The extremes of the hands' fore-aft separation about its slowly moving centre (a hand held
  // forward is not a swing).
  const SolverParams& p = params;
  const float separation =
      glm::dot(heading::flat(frame.wrist_ws[0] - frame.wrist_ws[1]), frame.body_heading_ws);
  centre_m_ = first_tick ? separation
                         : centre_m_ + (separation - centre_m_) *
                                           (dt_s / (p.gait_hand_centre_tau_s + dt_s));
  since_extreme_s_ += dt_s;
  const ExtremeDetector::Confirmed extreme =
      extremes_.update(separation - centre_m_, dt_s, p.gait_hand_hysteresis_m);
  if (!extreme.found) {
    return;
  }
  const float interval = since_extreme_s_ - extreme.age_s;
  if (std::fabs(extreme.value - previous_m_) >= p.gait_hand_swing_min_m &&
      glm::length(frame.hmd_velocity_ws) >= p.gait_lock_min_speed_mps) {
    // The left hand forward (a maximum): the right leg is forward, its foot landing.
    beat_interval_s_ = std::max(interval, 1e-3f);
    beat_foot_ = extreme.maximum ? 1 : 0;
  }
  previous_m_ = extreme.value;
  since_extreme_s_ = extreme.age_s;
}

}  // namespace embody::core
