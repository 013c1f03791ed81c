// The rule gait: the paper's Algorithms 1-5 and the [embody] predictive gait with its timing.
// docs/solver.md, "The tick, step by step", maps each algorithm to the functions below.
#include "embody/core/gait.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "heading.h"

namespace embody::core {
namespace {

using heading::flat;
using heading::heading_rotation;
using heading::kUp;
using heading::left_of;
using heading::mix_headings;
using heading::smoothstep01;

// A step or reset lands when its elapsed time is within this of its duration: a sum of float dts
// falls a hair short of the exact duration (60 ticks of 1/60 s sum to 0.99999994 s).
constexpr float kDurationToleranceS = 1e-4f;
// A step shorter than this is no step: the foot stays planted (metres).
constexpr float kMinStepM = 1e-3f;
// [embody] When both feet would step, the one that stepped last has its score scaled by this:
// feet alternate, unless the last one is much further behind (a walk, not a limp).
constexpr float kAlternationWeight = 0.7f;
// [embody] The distance trigger is never below this (metres): a zero trigger would divide by 0.
constexpr float kMinTriggerM = 1e-3f;
// [embody] At a head-bob minimum the trailing foot is about to lift: a foot this far from its spot
// (metres) steps, against gait_trigger_m between minima.
constexpr float kBobTimedTriggerM = 0.05f;
// [embody] A bob-timed step lands at least this long from now (seconds) and lasts between these
// (seconds): a late minimum or a short last period must not make a step a teleport, nor a long
// one a shuffle.
constexpr float kBobMinLandingS = 0.25f;
constexpr float kBobMinStepS = 0.2f;
constexpr float kBobMaxStepS = 0.6f;
// [embody] The trailing-foot rule needs this filtered HMD speed (m/s): slower, "behind along the
// direction of travel" is noise.
constexpr float kTrailingMinSpeedMps = 0.25f;
// [embody] An unreachable foot scores just past the trigger (1), more the further it is beyond
// reach, so it steps unless another foot is further behind.
constexpr float kUnreachableScore = 1.01f;
// [embody] Feet facing this far from the body (cos 120°) have no meaningful mean with the head's
// heading: the pelvis then keeps the body's.
constexpr float kTwistMinFeetDot = -0.5f;
// [embody] A re-timed swing past this eased progress keeps its target: re-basing the Bézier that
// late would fling the foot.
constexpr float kRetargetMaxProgress = 0.75f;
// [embody] A hand-swing beat lands its foot at the soonest this long from now (seconds) ...
constexpr float kMinLandInS = 0.04f;
// ... and a re-timed swing takes at least this long to land (seconds): no teleporting feet.
constexpr float kMinRetimedSwingS = 0.1f;
// [embody] The step period follows an interval between beats by this share (against one odd
// step), and only intervals inside (kMinWalkIntervalS, kMaxWalkIntervalS) count; the period stays
// within [kMinWalkIntervalS, kMaxWalkPeriodS] (1.1 to 3.3 steps/s, a walk's cadence).
constexpr float kPeriodFollowShare = 0.5f;
constexpr float kMinWalkIntervalS = 0.3f;
constexpr float kMaxWalkIntervalS = 1.f;
constexpr float kMaxWalkPeriodS = 0.9f;

}  // namespace

std::string_view to_string(StepEventKind kind) {
  switch (kind) {
    case StepEventKind::step_started:
      return "step_started";
    case StepEventKind::step_landed:
      return "step_landed";
    case StepEventKind::reset_started:
      return "reset_started";
    case StepEventKind::reset_ended:
      return "reset_ended";
  }
  return "unknown";
}

void StepEventSink::push(Foot foot, StepEventKind kind, const glm::vec3& position_ws,
                         const glm::vec3& target_ws) {
  if (count_ >= kMaxStepEvents) {
    return;  // cannot happen: at most two events per foot per tick
  }
  StepEvent& e = events_[count_++];
  e.foot = foot;
  e.kind = kind;
  e.position_ws = position_ws;
  e.target_ws = target_ws;
}

void Gait::reset(const GaitBody& body, const glm::vec3& hips_ws, const glm::vec3& heading_ws) {
  *this = Gait{};
  body_ = body;
  turn_heading_ws_ = heading_ws;
  for (int f = 0; f < 2; ++f) {
    GaitFoot& foot = feet_[f];
    foot.position_ws = neutral_foot_ws(static_cast<Foot>(f), hips_ws, heading_ws);
    foot.target_ws = foot.position_ws;
    foot.heading_ws = heading_ws;
  }
}

glm::vec3 Gait::neutral_foot_ws(Foot foot, const glm::vec3& hips_ws,
                                const glm::vec3& heading_ws) const {
  const float side = foot == Foot::left ? body_.stance_half_width_m : -body_.stance_half_width_m;
  glm::vec3 p = hips_ws + left_of(heading_ws) * side;
  p.y = body_.ground_y_m;
  return p;
}

void Gait::track_rhythm(const SolverParams& params, float dt_s, const TrackedFrame& frame,
                        bool first_tick) {
  if (params.gait_bob_min_m > 0.f) {
    bob_.update(params, dt_s, frame, first_tick);
  }
  if (params.gait_hand_swing_min_m > 0.f) {
    lock_since_event_s_ += dt_s;
    lock_next_lift_s_ -= dt_s;
  }
  hands_.update(params, dt_s, frame, first_tick);
  const glm::vec3& heading = frame.body_heading_ws;
  turn_heading_ws_ =
      params.turn_heading_tau_s > 0.f
          ? mix_headings(turn_heading_ws_, heading, dt_s / (params.turn_heading_tau_s + dt_s))
          : heading;
}

void Gait::start_step(const SolverParams& params, Foot which, const glm::vec3& target_in,
                      const glm::vec3& hips_ws, StepEventSink& events) {
  GaitFoot& foot = feet_[int(which)];
  const float ground = body_.ground_y_m;
  glm::vec3 target = target_in;
  target.y = ground;
  if (params.max_step_length_m > 0.f && params.gait_step_duration_s <= 0.f) {
    // [embody] keep the target within reach of the hips.
    const glm::vec3 hips_ground{hips_ws.x, ground, hips_ws.z};
    const glm::vec3 d = target - hips_ground;
    const float length = glm::length(d);
    if (length > params.max_step_length_m) {
      target = hips_ground + d * (params.max_step_length_m / length);
    }
  }
  const float magnitude = glm::length(target - foot.position_ws);
  if (magnitude < kMinStepM) {
    return;  // nothing to do; the foot stays planted
  }
  // Algorithm 4 lines 1-4: P0 = foot now, P2 = target, P1 = midpoint raised by the magnitude.
  foot.state = FootState::stepping;
  foot.start_ws = foot.position_ws;
  foot.target_ws = target;
  float height = params.step_height_factor * magnitude;
  if (params.max_step_height_m > 0.f) {
    height = std::min(height, params.max_step_height_m);
  }
  foot.apex_ws = 0.5f * (foot.start_ws + target);
  foot.apex_ws.y = ground + height;
  foot.start_heading_ws = foot.heading_ws;
  foot.target_heading_ws = foot.heading_ws;
  foot.t = 0.f;
  foot.elapsed_s = 0.f;
  foot.speed_modifier = magnitude;  // remembered |P0P2|; the modifier itself is per tick
  events.push(which, StepEventKind::step_started, foot.position_ws, target);
}

void Gait::start_reset(Foot which, const glm::vec3& hips_ws, const glm::vec3& heading_ws,
                       StepEventSink& events) {
  // Algorithm 5 line 1: disable control over the foot.
  GaitFoot& foot = feet_[int(which)];
  foot.state = FootState::resetting;
  foot.start_ws = foot.position_ws;
  foot.target_ws = neutral_foot_ws(which, hips_ws, heading_ws);
  foot.start_heading_ws = foot.heading_ws;
  foot.t = 0.f;
  foot.elapsed_s = 0.f;
  events.push(which, StepEventKind::reset_started, foot.position_ws, foot.target_ws);
}

void Gait::advance(const SolverParams& params, float dt_s, const TrackedFrame& frame,
                   const glm::vec3& hips_ws, StepEventSink& events) {
  const glm::vec3& heading = frame.body_heading_ws;
  for (int f = 0; f < 2; ++f) {
    GaitFoot& foot = feet_[f];
    const Foot which = static_cast<Foot>(f);
    if (foot.state == FootState::stepping) {
      // Algorithm 4 line 6: t += dt * (10 |step| + 10 |HMD speed|), at least dt / 1 s.
      const float modifier =
          params.gait_step_duration_s > 0.f
              ? foot.speed_modifier  // [embody] 1 / the step's duration, set at its start
              : step_speed_modifier(foot.speed_modifier, frame.hmd_speed_mps,
                                    params.step_length_factor, params.hmd_speed_factor,
                                    params.max_step_duration_s);
      foot.t += dt_s * modifier;
      foot.elapsed_s += dt_s;
      // §2.4 rule 2: land no later than max_step_duration_s.
      if (foot.t >= 1.f || foot.elapsed_s >= params.max_step_duration_s - kDurationToleranceS) {
        foot.t = 1.f;
        foot.position_ws = foot.target_ws;  // exactly the target, on the ground
        foot.heading_ws = foot.target_heading_ws;
        foot.state = FootState::planted;
        cooldown_s_ = params.step_cooldown_s;
        events.push(which, StepEventKind::step_landed, foot.position_ws, foot.target_ws);
      } else {
        const float u = params.step_easing ? smoothstep01(foot.t) : foot.t;
        foot.position_ws = quadratic_bezier(foot.start_ws, foot.apex_ws, foot.target_ws, u);
        foot.heading_ws = mix_headings(foot.start_heading_ws, foot.target_heading_ws, u);
      }
    } else if (foot.state == FootState::resetting) {
      // Algorithm 5 line 2: wait, while the uncontrolled foot falls back to neutral.
      foot.elapsed_s += dt_s;
      foot.target_ws = neutral_foot_ws(which, hips_ws, heading);
      if (foot.elapsed_s >= params.reset_duration_s - kDurationToleranceS) {
        // Lines 3-5: control back, rotation to neutral, target = where the foot is.
        foot.position_ws = foot.target_ws;
        foot.heading_ws = heading;
        foot.t = 1.f;
        foot.state = FootState::planted;
        events.push(which, StepEventKind::reset_ended, foot.position_ws, foot.target_ws);
      } else {
        foot.t = foot.elapsed_s / params.reset_duration_s;
        foot.position_ws = glm::mix(foot.start_ws, foot.target_ws, smoothstep01(foot.t));
        foot.heading_ws = mix_headings(foot.start_heading_ws, heading, foot.t);
      }
    }
  }
  if (frame.lost && params.reset_on_tracking_loss) {
    start_reset(Foot::left, hips_ws, heading, events);
    start_reset(Foot::right, hips_ws, heading, events);
  }
  if (cooldown_s_ > 0.f) {
    cooldown_s_ = std::max(0.f, cooldown_s_ - dt_s);
  }
}

void Gait::follow_match(const MatchGaitOutput& m, float dt_s, StepEventSink& events) {
  for (int f = 0; f < 2; ++f) {
    GaitFoot& foot = feet_[f];
    const Foot which = static_cast<Foot>(f);
    foot.position_ws = m.ankle_ws[f] - kUp * body_.ankle_above_sole_m[f];
    foot.position_ws.y = std::max(foot.position_ws.y, body_.ground_y_m);
    const glm::vec3 toes = flat(m.toe_ws[f] - m.ankle_ws[f]);
    if (glm::dot(toes, toes) > 1e-6f) {
      foot.heading_ws = toes / glm::length(toes);
    }
    foot.state = m.planted[f] ? FootState::planted : FootState::stepping;
    foot.target_ws = foot.position_ws;
    foot.t = 0.f;
    if (m.lifted[f]) {
      events.push(which, StepEventKind::step_started, foot.position_ws, foot.position_ws);
    }
    if (m.landed[f]) {
      events.push(which, StepEventKind::step_landed, foot.position_ws, foot.position_ws);
    }
  }
  if (cooldown_s_ > 0.f) {
    cooldown_s_ = std::max(0.f, cooldown_s_ - dt_s);
  }
}

void Gait::settle(const glm::vec3& hips_ws, const glm::vec3& heading_ws) {
  for (int f = 0; f < 2; ++f) {
    GaitFoot& foot = feet_[f];
    if (foot.state == FootState::planted) {
      foot.position_ws = neutral_foot_ws(static_cast<Foot>(f), hips_ws, heading_ws);
      foot.target_ws = foot.position_ws;
    }
  }
}

glm::vec3 Gait::pelvis_heading_ws(const SolverParams& params,
                                  const glm::vec3& body_heading_ws) const {
  if (!(params.hips_yaw_feet_weight > 0.f)) {
    return body_heading_ws;
  }
  // [embody] trunk twist: the pelvis turns part-way between the feet and the head.
  const glm::vec3 feet_heading = mix_headings(feet_[0].heading_ws, feet_[1].heading_ws, 0.5f);
  return glm::dot(feet_heading, body_heading_ws) > kTwistMinFeetDot
             ? mix_headings(body_heading_ws, feet_heading, params.hips_yaw_feet_weight)
             : body_heading_ws;
}

void Gait::decide(const SolverParams& params, const BalanceState& balance,
                  const TrackedFrame& frame, const glm::vec3& hips_ws,
                  const glm::vec3& hips_heading_ws, StepEventSink& events) {
  if (params.gait_step_duration_s > 0.f) {
    predictive_gait(params, frame, hips_ws, hips_heading_ws, events);  // instead of Alg. 1-3
    return;
  }
  balance_rules(params, balance, frame.body_heading_ws, hips_ws, events);
}

void Gait::balance_rules(const SolverParams& p, const BalanceState& balance,
                         const glm::vec3& heading, const glm::vec3& hips_ws,
                         StepEventSink& events) {
  // "The avatar cannot initiate a new step while either of the feet are in motion" (§2.4).
  if (feet_[0].state != FootState::planted || feet_[1].state != FootState::planted ||
      cooldown_s_ > 0.f) {
    return;
  }
  const glm::vec3& cop = balance.cop_ws;
  const glm::vec3& q = balance.q_ws;
  const float ground = body_.ground_y_m;
  const glm::vec3& left = feet_[0].position_ws;
  const glm::vec3& right = feet_[1].position_ws;
  if (balance.imbalanced) {
    // Lines 4-15: φ's quadrant picks F_D; then Algorithm 2 (Check Distance).
    const Foot dynamic = dynamic_foot_for_phi(balance.phi_rad);
    const Foot stat = dynamic == Foot::left ? Foot::right : Foot::left;
    const glm::vec3& fd = feet_[int(dynamic)].position_ws;
    const glm::vec3& fs = feet_[int(stat)].position_ws;
    const float fs_cop = glm::length(fs - cop);
    const float fd_cop = glm::length(fd - cop);
    if (fs_cop < p.check_distance_cop_m || fd_cop < p.check_distance_cop_m) {
      if (glm::length(flat(q - fs)) <= p.check_distance_q_m) {
        // Lines 2-5: F_D steps to the reflection of F_S through Q (Algorithm 3).
        start_step(p, dynamic, step_target(fs, q, ground), hips_ws, events);
      } else {
        // Lines 6-9: F_S has drifted too far from Q; it steps instead, reflected about F_D.
        start_step(p, stat, step_target(fd, q, ground), hips_ws, events);
      }
    } else {
      // Lines 12-17: both feet are far from COP: reset them (Algorithm 5).
      start_reset(Foot::left, hips_ws, heading, events);
      start_reset(Foot::right, hips_ws, heading, events);
    }
    if (p.foot_yaw_follows_body) {
      for (auto& foot : feet_) {
        if (foot.state == FootState::stepping) {
          foot.target_heading_ws = heading;
        }
      }
    }
    return;
  }
  // Line 16-17 (and every balanced tick): the planted feet stay on the ground; nothing to move.

  if (p.max_stance_width_m > 0.f && glm::length(left - right) > p.max_stance_width_m) {
    // [embody] Max stance width: the foot farther from Q returns under its hip.
    const Foot far =
        glm::length(flat(q - left)) >= glm::length(flat(q - right)) ? Foot::left : Foot::right;
    start_step(p, far, neutral_foot_ws(far, hips_ws, heading), hips_ws, events);
    if (feet_[int(far)].state == FootState::stepping) {
      feet_[int(far)].target_heading_ws = heading;
    }
    return;
  }
  if (p.turn_in_place_rad > 0.f) {
    // [embody] Turn in place: the foot whose heading differs most from the body's steps round.
    const float dl = std::fabs(signed_angle_about_up(feet_[0].heading_ws, heading));
    const float dr = std::fabs(signed_angle_about_up(feet_[1].heading_ws, heading));
    if (std::max(dl, dr) > p.turn_in_place_rad) {
      const Foot turn = dl >= dr ? Foot::left : Foot::right;
      start_step(p, turn, neutral_foot_ws(turn, hips_ws, heading), hips_ws, events);
      GaitFoot& foot = feet_[int(turn)];
      if (foot.state == FootState::stepping) {
        foot.target_heading_ws = heading;
      } else {
        foot.heading_ws = heading;  // already in place: turn on the spot
      }
    }
  }
}

void Gait::predictive_gait(const SolverParams& p, const TrackedFrame& frame,
                           const glm::vec3& hips_ws, const glm::vec3& hips_heading_ws,
                           StepEventSink& events) {
  const GaitLock lock = p.gait_hand_swing_min_m > 0.f ? phase_locked_gait(p, frame, hips_ws, events)
                                                      : GaitLock::unlocked;
  if (lock == GaitLock::handled) {
    return;
  }
  const bool locked = lock == GaitLock::waiting;
  if (feet_[0].state != FootState::planted || feet_[1].state != FootState::planted ||
      cooldown_s_ > 0.f) {
    return;  // one foot always on the ground, as in the paper
  }
  // Each foot's spot: beside the pelvis on the ground, across the body's heading; where it will
  // be gait_predict_s from now decides whether the foot steps.
  const glm::vec3& heading = frame.body_heading_ws;
  const glm::vec3 root{hips_ws.x, body_.ground_y_m, hips_ws.z};
  const glm::vec3 left_ws = left_of(heading);
  const float half_width = body_.stance_half_width_m;
  const glm::vec3 velocity = flat(frame.hmd_velocity_ws);
  float best_score = 0.f;
  int best = -1;
  float scores[2] = {0.f, 0.f};
  float duration = p.gait_step_duration_s;
  float landing_s = duration;  // when the real foot will be down again, from now
  float trigger = std::max(p.gait_trigger_m, kMinTriggerM);
  bool bob_timed = false;
  if (locked) {
    trigger *= p.gait_bob_trigger_factor;  // the phase lock times the steps; this is a backstop
  } else if (p.gait_bob_min_m > 0.f && bob_.recent()) {
    // Walking with a head bob: steps start at the bob's minima, lasting most of a period.
    if (bob_.step_due()) {
      bob_timed = true;
      trigger = kBobTimedTriggerM;
      landing_s =
          std::max(bob_.period_s() - p.gait_bob_delay_s + bob_.pending_s(), kBobMinLandingS);
      duration = std::clamp(p.gait_bob_step_share * landing_s, kBobMinStepS, kBobMaxStepS);
    } else {
      trigger *= p.gait_bob_trigger_factor;
    }
  }
  // [embody] Walking, a planted foot the leg can no longer reach steps: it would hang in the air
  // behind the body.
  const bool reach_rule =
      p.gait_unreachable_step_m > 0.f && glm::length(velocity) >= p.gait_lock_min_speed_mps;
  const glm::quat hips_rot =
      reach_rule ? heading_rotation(hips_heading_ws) : glm::quat(1.f, 0.f, 0.f, 0.f);
  for (int f = 0; f < 2; ++f) {
    const glm::vec3 spot = root + left_ws * (f == 0 ? half_width : -half_width);
    const float error =
        glm::length(flat(spot + velocity * p.gait_predict_s - feet_[f].position_ws));
    float score = error / trigger;
    if (p.turn_in_place_rad > 0.f) {
      const float yaw = std::fabs(signed_angle_about_up(feet_[f].heading_ws, turn_heading_ws_));
      score = std::max(score, yaw / p.turn_in_place_rad);
    }
    if (reach_rule) {
      const glm::vec3 hip = hips_ws + hips_rot * body_.hip_joint_ls[f];
      const glm::vec3 ankle = feet_[f].position_ws + kUp * body_.ankle_above_sole_m[f];
      const float beyond = glm::length(ankle - hip) - body_.leg_m;
      if (beyond > p.gait_unreachable_step_m) {
        score = std::max(score, kUnreachableScore + beyond);
      }
    }
    if (f == last_stepped_) {
      score *= kAlternationWeight;
    }
    scores[f] = score;
    if (score > best_score) {
      best_score = score;
      best = f;
    }
  }
  if (p.gait_trailing_foot_on_bob && bob_timed &&
      glm::dot(velocity, velocity) > kTrailingMinSpeedMps * kTrailingMinSpeedMps) {
    // [embody] The minimum starts the trailing foot's step: the one furthest behind along the
    // direction of travel. A foot that landed ahead of its spot is passed by the body; stepping
    // it again would be a limp.
    const float behind0 = glm::dot(feet_[0].position_ws - feet_[1].position_ws, velocity);
    best = behind0 < 0.f ? 0 : 1;
    best_score = scores[best];
  }
  if (best < 0 || best_score <= 1.f) {
    return;
  }
  const Foot which = static_cast<Foot>(best);
  const glm::vec3 spot = root + left_ws * (best == 0 ? half_width : -half_width);
  glm::vec3 target = spot + velocity * (landing_s + p.gait_lead_s);
  if (p.max_step_length_m > 0.f) {
    // Within reach of where the pelvis will be when the foot lands.
    const glm::vec3 landing_root = root + velocity * landing_s;
    const glm::vec3 d = target - landing_root;
    const float length = glm::length(d);
    if (length > p.max_step_length_m) {
      target = landing_root + d * (p.max_step_length_m / length);
    }
  }
  start_step(p, which, target, hips_ws, events);
  bob_.consume();
  GaitFoot& foot = feet_[best];
  if (foot.state == FootState::stepping) {
    foot.speed_modifier = 1.f / duration;
    foot.target_heading_ws = heading;
  } else {
    foot.heading_ws = heading;  // already in place: turn on the spot
  }
  last_stepped_ = std::uint8_t(best);
}

bool Gait::lock_is_on(const SolverParams& p, const TrackedFrame& frame) const {
  return lock_since_event_s_ < p.gait_lock_timeout_periods * lock_period_s_ &&
         glm::length(frame.hmd_velocity_ws) >= p.gait_lock_min_speed_mps &&
         (p.gait_lock_tolerance <= 0.f || lock_regular_peaks_ >= 2);
}

Gait::GaitLock Gait::phase_locked_gait(const SolverParams& p, const TrackedFrame& frame,
                                       const glm::vec3& hips_ws, StepEventSink& events) {
  const float swing_s = p.gait_swing_share * lock_period_s_;
  if (hands_.beat()) {
    hand_swing_beat(p, frame, hips_ws);
  }
  if (!lock_is_on(p, frame)) {
    lock_scheduled_ = false;
    return GaitLock::unlocked;
  }
  if (feet_[0].state != FootState::planted || feet_[1].state != FootState::planted) {
    return GaitLock::handled;  // a late foot delays the lift-off: never two feet up at once
  }
  if (!lock_scheduled_ || lock_next_lift_s_ > 0.f) {
    // Not yet: only a foot left far behind (the distance trigger, widened) steps before then.
    return GaitLock::waiting;
  }
  const int which = lock_next_foot_;
  lock_next_foot_ = std::uint8_t(1 - which);
  start_step(p, static_cast<Foot>(which), landing_target(p, which, swing_s, frame, hips_ws),
             hips_ws, events);
  GaitFoot& foot = feet_[which];
  if (foot.state == FootState::stepping) {
    foot.speed_modifier = 1.f / swing_s;
    foot.target_heading_ws = frame.body_heading_ws;
  }
  last_stepped_ = std::uint8_t(which);
  // Free-running until the next maximum corrects it: the next lift-off one period later.
  lock_next_lift_s_ += lock_period_s_;
  return GaitLock::handled;
}

void Gait::hand_swing_beat(const SolverParams& p, const TrackedFrame& frame,
                           const glm::vec3& hips_ws) {
  // A beat names the foot that lands (hands_.landing_foot()) and when: gait_hand_lag_s after the
  // extreme. The time between beats is a step period.
  const float interval = hands_.beat_interval_s();
  const float since_extreme = hands_.since_extreme_s();
  lock_since_event_s_ = since_extreme;
  // The lock holds only after regular beats (gait_lock_tolerance): two intervals in a row, each
  // within the tolerance of the one before (not of the smoothed period, which needs several beats
  // to settle on a slow walk).
  const bool regular = std::fabs(interval - lock_previous_interval_s_) <=
                       p.gait_lock_tolerance * lock_previous_interval_s_;
  lock_previous_interval_s_ = interval;
  lock_regular_peaks_ = regular ? std::uint8_t(std::min(lock_regular_peaks_ + 1, 255)) : 0;
  follow_step_period(interval);
  const float swing = p.gait_swing_share * lock_period_s_;
  // Walking backwards the foot forward of the body is the trailing one: the other one lands.
  const glm::vec3 travel = flat(frame.hmd_velocity_ws);
  const bool backwards = glm::dot(travel, frame.body_heading_ws) < 0.f;
  const int landing = backwards ? 1 - hands_.landing_foot() : hands_.landing_foot();
  // When the foot should land, from now: negative when the extreme was confirmed after that
  // (the schedule keeps the true beat; a foot still in the air lands as soon as it can).
  const float beat_in = p.gait_hand_lag_s - since_extreme;
  const float land_in = std::max(beat_in, kMinLandInS);
  GaitFoot& lander = feet_[landing];
  GaitFoot& other = feet_[1 - landing];
  // In phase, the landing foot is the leading one (along the direction of travel).
  const bool lander_leads = glm::dot(flat(lander.position_ws - other.position_ws), travel) >= 0.f;
  if (lander.state == FootState::stepping) {
    // Re-timed to land on the beat.
    lander.speed_modifier = std::max(1.f - lander.t, 0.f) / std::max(land_in, kMinRetimedSwingS);
    retarget_step(p, landing, std::max(land_in, kMinRetimedSwingS), frame, hips_ws);
    lock_next_foot_ = std::uint8_t(1 - landing);
    lock_next_lift_s_ = beat_in + lock_period_s_ - swing;
  } else if (!lander_leads) {
    // Out of phase: this foot is still behind. It steps next, as soon as both feet are down.
    lock_next_foot_ = std::uint8_t(landing);
    lock_next_lift_s_ = 0.f;
  } else if (other.state == FootState::stepping) {
    // It landed early and the other foot is already swinging: that one lands one period after
    // this beat, then this foot is next.
    other.speed_modifier =
        std::max(1.f - other.t, 0.f) / std::max(beat_in + lock_period_s_, kMinRetimedSwingS);
    retarget_step(p, 1 - landing, std::max(beat_in + lock_period_s_, kMinRetimedSwingS), frame,
                  hips_ws);
    lock_next_foot_ = std::uint8_t(landing);
    lock_next_lift_s_ = beat_in + 2.f * lock_period_s_ - swing;
  } else {
    // It landed early: the other foot lifts so that it lands one period after this beat.
    lock_next_foot_ = std::uint8_t(1 - landing);
    lock_next_lift_s_ = beat_in + lock_period_s_ - swing;
  }
  lock_scheduled_ = true;
}

void Gait::follow_step_period(float interval_s) {
  // The period follows the time between beats part-way (against one odd step); intervals that
  // are no step of a walk are ignored.
  if (interval_s > kMinWalkIntervalS && interval_s < kMaxWalkIntervalS) {
    lock_period_s_ += kPeriodFollowShare *
                      (std::clamp(interval_s, kMinWalkIntervalS, kMaxWalkPeriodS) - lock_period_s_);
  }
}

void Gait::retarget_step(const SolverParams& p, int which, float land_in_s,
                         const TrackedFrame& frame, const glm::vec3& hips_ws) {
  // A re-timed swing lands somewhere else: where the pelvis will be then, plus the lead. The
  // Bézier is re-based so that the foot does not jump: with u the eased parameter now, the new
  // start P0' solves B(u) = (1-u)² P0' + 2u(1-u) P1' + u² P2' = the foot's position. Late in the
  // swing that would fling the foot, so the target is kept.
  GaitFoot& foot = feet_[which];
  const float u = p.step_easing ? smoothstep01(foot.t) : foot.t;
  if (u > kRetargetMaxProgress) {
    return;
  }
  glm::vec3 target = landing_target(p, which, land_in_s, frame, hips_ws);
  target.y = body_.ground_y_m;
  glm::vec3 apex = 0.5f * (foot.start_ws + target);
  apex.y = foot.apex_ws.y;
  const float a = 1.f - u;
  foot.start_ws = (foot.position_ws - (2.f * u * a) * apex - (u * u) * target) / (a * a);
  foot.apex_ws = apex;
  foot.target_ws = target;
}

glm::vec3 Gait::landing_target(const SolverParams& p, int foot, float landing_in_s,
                               const TrackedFrame& frame, const glm::vec3& hips_ws) const {
  // Beside where the pelvis will be when the foot lands, plus the lead: the foot stays planted
  // while the body passes over it, so it lands ahead by half the distance covered meanwhile.
  const glm::vec3 root{hips_ws.x, body_.ground_y_m, hips_ws.z};
  const glm::vec3 left_ws = left_of(frame.body_heading_ws);
  const glm::vec3 velocity = flat(frame.hmd_velocity_ws);
  const glm::vec3 landing_root = root + velocity * landing_in_s;
  glm::vec3 target =
      landing_root +
      left_ws * (foot == 0 ? body_.stance_half_width_m : -body_.stance_half_width_m) +
      velocity * (p.gait_stance_lead_share * lock_period_s_);
  if (p.max_step_length_m > 0.f) {
    const glm::vec3 d = target - landing_root;
    const float length = glm::length(d);
    if (length > p.max_step_length_m) {
      target = landing_root + d * (p.max_step_length_m / length);
    }
  }
  return target;
}

}  // namespace embody::core
