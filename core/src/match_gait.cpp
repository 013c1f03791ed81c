// The match gait (docs/motion-matching.md): search, playback, inertialization, planted feet.
#include "embody/core/match_gait.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "embody/core/solver_params.h"
#include "embody/core/two_bone_ik.h"

namespace embody::core {
namespace {

constexpr float kLn2 = 0.69314718f;
// How fast trust in the match follows the familiarity of what the user does: slow enough that a
// single odd search does not drop the legs to standing, fast enough to catch a side step.
constexpr float kTrustHalfLifeS = 0.25f;
// A best match in the played clip this close ahead of or behind the cursor is the same motion:
// keep playing rather than jump (a jump of a frame or two is only noise).
constexpr int kNearFrames = 3;
// The top of a released foot's arc above the matched foot, per metre of the gap it had to catch up
// when it was released (m/m): a foot that moves to where the played frame has it steps through the
// air on 4·top·s·(1 − s), s the share of the gap covered, rather than gliding along the floor; it
// leaves and meets the floor with no jump. Chosen on the held-out table (docs/motion-matching.md,
// "Feet, guards and the legs": 0.15, 0.3 and 0.5 tried).
constexpr float kArcTopPerGap = 0.3f;

glm::vec3 flat(const glm::vec3& v) {
  return {v.x, 0.f, v.z};
}

// a + (b - a) t, or a + b s, field by field.
MatchPose mix(const MatchPose& a, const MatchPose& b, float t) {
  MatchPose r;
  r.pelvis_hs = a.pelvis_hs + (b.pelvis_hs - a.pelvis_hs) * t;
  r.pelvis_forward_hs = a.pelvis_forward_hs + (b.pelvis_forward_hs - a.pelvis_forward_hs) * t;
  for (std::size_t s = 0; s < 2; ++s) {
    r.knee_hs[s] = a.knee_hs[s] + (b.knee_hs[s] - a.knee_hs[s]) * t;
    r.ankle_hs[s] = a.ankle_hs[s] + (b.ankle_hs[s] - a.ankle_hs[s]) * t;
    r.toe_hs[s] = a.toe_hs[s] + (b.toe_hs[s] - a.toe_hs[s]) * t;
    r.contact[s] = t < 0.5f ? a.contact[s] : b.contact[s];
  }
  return r;
}

MatchPose add_scaled(const MatchPose& a, const MatchPose& b, float s) {
  MatchPose r = a;
  r.pelvis_hs += b.pelvis_hs * s;
  r.pelvis_forward_hs += b.pelvis_forward_hs * s;
  for (std::size_t i = 0; i < 2; ++i) {
    r.knee_hs[i] += b.knee_hs[i] * s;
    r.ankle_hs[i] += b.ankle_hs[i] * s;
    r.toe_hs[i] += b.toe_hs[i] * s;
  }
  return r;
}

// Every vector of `a` times s (the inertialization offset's decay; contacts are not offsets).
MatchPose scaled(const MatchPose& a, float s) {
  MatchPose r = a;
  r.pelvis_hs *= s;
  r.pelvis_forward_hs *= s;
  for (std::size_t i = 0; i < 2; ++i) {
    r.knee_hs[i] *= s;
    r.ankle_hs[i] *= s;
    r.toe_hs[i] *= s;
  }
  return r;
}

// How far a match is trusted, from its tracking cost on the database's familiarity scale: 1 at
// or below familiar_cost, 0 at or above unfamiliar_cost, linear between.
float familiarity(const MotionDatabase& db, float cost) {
  if (!std::isfinite(db.unfamiliar_cost) || !(db.unfamiliar_cost > db.familiar_cost)) {
    return 1.f;  // a database of one group has no scale: every match is trusted
  }
  return std::clamp((db.unfamiliar_cost - cost) / (db.unfamiliar_cost - db.familiar_cost), 0.f,
                    1.f);
}

}  // namespace

void MatchGait::reset(float eye_height_m, float ground_y_m, const glm::vec3& hmd_ws,
                      const glm::quat& hmd_orientation_ws, const glm::vec3& left_wrist_ws,
                      const glm::vec3& right_wrist_ws, const std::array<glm::vec3, 2>& ankles_ws,
                      float search_phase_s) {
  *this = MatchGait{};
  search_phase_s_ = search_phase_s;
  eye_height_m_ = eye_height_m;
  ground_y_m_ = ground_y_m;
  heading_ws_ = hmd_heading(hmd_orientation_ws, glm::vec3(0.f, 0.f, -1.f));
  history_.reset(hmd_ws, heading_ws_, left_wrist_ws, right_wrist_ws);
  ankles_ws_ = ankles_ws;
}

MatchPose MatchGait::source_pose(const MotionDatabase& db) const {
  MatchPose sum = scaled(db.poses[std::size_t(frames_[0])], 0.f);
  float contact[2] = {0.f, 0.f};
  const auto add = [&](const MatchPose& pose) {
    add_to(sum, pose);
    contact[0] += pose.contact[0];
    contact[1] += pose.contact[1];
  };
  for (int c = 0; c < count_; ++c) {
    const auto frame = std::size_t(frames_[std::size_t(c)]);
    // On a frame (at the database's rate, every tick) the stored pose itself: no copy, no mix.
    if (fraction_ > 0.f && db.frames_left[frame] > 0) {
      add(mix(db.poses[frame], db.poses[frame + 1], fraction_));
    } else {
      add(db.poses[frame]);
    }
  }
  const float inv = 1.f / float(count_);
  MatchPose mean = scaled(sum, inv);
  // Each foot's contact: the share of the candidates that have it on the ground.
  mean.contact = {contact[0] * inv, contact[1] * inv};
  return mean;
}

bool match_foot_down(bool planted, float down_share, float release_share) {
  // Hysteresis: a foot comes down with the majority of the candidates but goes up only with
  // `release_share` of them, so it neither patters while they disagree nor skims the floor after
  // most have landed (held out, docs/motion-matching.md "Feet, guards and the legs").
  constexpr float kEps = 1e-4f;  // shares are multiples of 1/candidates
  if (planted) {
    const float up_share = 1.f - down_share;
    return !(up_share >= release_share - kEps && up_share > 0.5f + kEps);  // a tie keeps it down
  }
  return down_share >= 0.5f - kEps;
}

float match_search_phase(int index, float search_interval_s, float tick_s) {
  const int phases = std::max(1, int(std::lround(search_interval_s / tick_s)));
  return float(index % phases) / float(phases);
}

void MatchGait::release(FootLock& foot, const glm::vec3& target_ws, float swing_s) {
  foot.locked = false;
  foot.offset_ws = foot.lock_ws - target_ws;
  foot.gap_at_release_m = glm::length(flat(foot.offset_ws));
  foot.swing_left_s = swing_s;
}

// Frames of one clip are consecutive: `a` and `b` (within kNearFrames) are in one clip when their
// frames left agree.
bool same_clip_near(const MotionDatabase& db, int a, int b) {
  const int d = b - a;
  return d <= kNearFrames && d >= -kNearFrames &&
         db.frames_left[std::size_t(b)] + d == db.frames_left[std::size_t(a)];
}

void MatchGait::step(const MotionDatabase& db, const SolverParams& p, float dt_s,
                     const glm::vec3& hmd_ws, const glm::quat& hmd_orientation_ws,
                     const glm::vec3& left_wrist_ws, const glm::vec3& right_wrist_ws,
                     bool imbalanced, MatchGaitOutput& out) {
  heading_ws_ = hmd_heading(hmd_orientation_ws, heading_ws_);
  if (searches_ == 0 && count_ == 0) {
    // The first tick after a reset: the history starts still here, not at the calibration pose
    // (the user may have moved since; a jump from there would read as a burst of velocity, and
    // the first search would play frames of a motion nobody made).
    history_.reset(hmd_ws, heading_ws_, left_wrist_ws, right_wrist_ws);
  }
  history_.push(dt_s, hmd_ws, heading_ws_, left_wrist_ws, right_wrist_ws);

  // Playback: the cursors move through their clips at the database's rate.
  if (count_ > 0) {
    fraction_ += dt_s * db.frame_rate_hz;
    while (fraction_ >= 1.f) {
      fraction_ -= 1.f;
      for (int c = 0; c < count_; ++c) {
        int& frame = frames_[std::size_t(c)];
        if (db.frames_left[std::size_t(frame)] > 0) {
          ++frame;
        } else {
          search_due_ = true;  // a clip ended: find where to go on (it holds its last frame)
        }
      }
    }
  }
  since_search_s_ += dt_s;
  if (since_search_s_ >= p.match_search_interval_s) {
    search_due_ = true;
  }

  if (search_due_) {
    float raw[kMatchFeatureCount];
    float query[kMatchFeatureCount];
    history_.features(eye_height_m_, ground_y_m_, ankles_ws_, raw);
    standardise_query(db, raw, query);
    float projected[kMatchSearchDims];
    project_query(db, query, projected);
    const int min_left = std::max(1, int(p.match_min_play_s * db.frame_rate_hz));
    MatchResult best[kMatchMaxCandidates];
    const int found = search_best(db, projected, min_left, int(p.match_candidates), best,
                                  std::span<const int>(frames_.data(), std::size_t(count_)));
    ++searches_;
    if (found > 0) {
      trust_target_ = familiarity(db, tracking_cost(db, best[0].frame, query));
    }
    if (found > 0) {
      std::array<int, kMatchMaxCandidates> next{};
      bool changed = found != count_;
      for (int c = 0; c < found; ++c) {
        next[std::size_t(c)] = best[c].frame;
        // A candidate a frame or two from one already playing is that one: keep playing it.
        for (int o = 0; o < count_; ++o) {
          if (same_clip_near(db, frames_[std::size_t(o)], best[c].frame)) {
            next[std::size_t(c)] = frames_[std::size_t(o)];
            break;
          }
        }
        changed = changed || next[std::size_t(c)] != frames_[std::size_t(c)];
      }
      if (changed) {
        if (count_ > 0) {
          // Inertialization: carry the difference between where the pose was and where the new
          // frames start, and let it decay (the output stays continuous across the jump).
          MatchPose old_pose = source_pose(db);
          add_to(old_pose, offset_);
          frames_ = next;
          count_ = found;
          offset_ = add_scaled(old_pose, source_pose(db), -1.f);
          ++jumps_;
        } else {
          frames_ = next;
          count_ = found;
        }
      }
    } else if (count_ == 0) {
      frames_[0] = 0;  // nothing is searchable (every clip shorter than min_left): play frame 0
      count_ = 1;
    }
    since_search_s_ = search_phase_s_;  // the phase shifts the first interval only
    search_phase_s_ = 0.f;
    search_due_ = false;
  }

  const float decay = p.match_blend_halflife_s > 0.f
                          ? exp_of_nonpositive(-kLn2 * dt_s / p.match_blend_halflife_s)
                          : 0.f;
  offset_ = scaled(offset_, decay);
  trust_ += (trust_target_ - trust_) * (1.f - exp_of_nonpositive(-kLn2 * dt_s / kTrustHalfLifeS));
  // An unfamiliar motion falls back towards the database's standing pose under the head (the
  // lower body a still person has), as far as the match is not trusted.
  MatchPose played = source_pose(db);
  add_to(played, offset_);
  const MatchPose pose = mix(db.rest_pose, played, trust_);

  // Heading space -> world: x along the user's right, z along the heading, scaled to the avatar.
  const glm::vec3 forward = heading_ws_;
  const glm::vec3 right{-forward.z, 0.f, forward.x};
  const float h = eye_height_m_;
  const auto horizontal_ws = [&](const glm::vec3& v) {
    return glm::vec3(hmd_ws.x, 0.f, hmd_ws.z) + (right * v.x + forward * v.z) * h;
  };
  const auto on_ground_ws = [&](const glm::vec3& v) {
    glm::vec3 w = horizontal_ws(v);
    w.y = ground_y_m_ + v.y * h;
    return w;
  };
  out.pelvis_ws = horizontal_ws(pose.pelvis_hs);
  out.pelvis_ws.y = hmd_ws.y + pose.pelvis_hs.y * h;
  {
    const glm::vec3 f = right * pose.pelvis_forward_hs.x + forward * pose.pelvis_forward_hs.z;
    const float length = std::sqrt(f.x * f.x + f.z * f.z);
    out.pelvis_forward_ws = length > 1e-4f ? glm::vec3(f.x / length, 0.f, f.z / length) : forward;
  }

  // Planted feet: held where they were put down until the frame lifts them or a guard does.
  out.lifted = {false, false};
  out.landed = {false, false};
  std::array<glm::vec3, 2> target_ws{};
  for (std::size_t s = 0; s < 2; ++s) {
    target_ws[s] = on_ground_ws(pose.ankle_hs[s]);
  }
  if (imbalanced && feet_[0].locked && feet_[1].locked) {
    // The paper's balance test (Algorithm 1): the centre of mass has left the support with both
    // feet down, so one must step: the one farther from where the captured frame has it.
    const float d0 = glm::length(flat(feet_[0].lock_ws - target_ws[0]));
    const float d1 = glm::length(flat(feet_[1].lock_ws - target_ws[1]));
    const std::size_t farther = d0 >= d1 ? 0 : 1;
    release(feet_[farther], target_ws[farther], p.match_guard_swing_s);
    out.lifted[farther] = true;
  }
  const float foot_decay = p.match_foot_halflife_s > 0.f
                               ? exp_of_nonpositive(-kLn2 * dt_s / p.match_foot_halflife_s)
                               : 0.f;
  for (std::size_t s = 0; s < 2; ++s) {
    FootLock& foot = feet_[s];
    const bool contact = match_foot_down(foot.locked, pose.contact[s], p.match_release_share);
    glm::vec3 ankle;
    if (foot.locked) {
      const bool drifted = glm::length(flat(foot.lock_ws - target_ws[s])) > p.match_unlock_m;
      if (!contact || drifted) {
        release(foot, target_ws[s], drifted ? p.match_guard_swing_s : 0.f);
        out.lifted[s] = true;
      }
    }
    if (foot.locked) {
      ankle = foot.lock_ws;
    } else {
      foot.offset_ws *= foot_decay;
      ankle = target_ws[s] + foot.offset_ws;
      foot.swing_left_s = std::max(0.f, foot.swing_left_s - dt_s);
      if (contact && foot.swing_left_s <= 0.f && !out.lifted[s]) {
        foot.locked = true;
        foot.lock_ws = ankle;
        foot.offset_ws = glm::vec3(0.f);
        out.landed[s] = true;
      } else {
        // A foot that still has ground to cover travels through the air, not along the floor:
        // 4·top·s·(1 − s) with s = 1 − gap / gap at release, i.e. 4·top·gap·(gap0 − gap) / gap0.
        const float gap0 = foot.gap_at_release_m;
        if (gap0 > 1e-4f) {
          const float gap = glm::length(flat(foot.offset_ws));
          ankle.y += 4.f * kArcTopPerGap * gap * std::max(0.f, gap0 - gap) / gap0;
        }
      }
    }
    const glm::vec3 shift = ankle - target_ws[s];
    out.ankle_ws[s] = ankle;
    out.knee_ws[s] = on_ground_ws(pose.knee_hs[s]) + shift;
    out.toe_ws[s] = on_ground_ws(pose.toe_hs[s]) + shift;
    if (out.landed[s]) {
      foot.lock_toe_ws = out.toe_ws[s];
    } else if (foot.locked) {
      out.toe_ws[s] = foot.lock_toe_ws;
    }
    out.planted[s] = foot.locked;
    ankles_ws_[s] = ankle;
  }
}

}  // namespace embody::core
