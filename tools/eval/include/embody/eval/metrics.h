// Accuracy metrics of a solved body against a captured one, both sampled at the same ticks, in
// metres and world space. Every metric is computed from joint positions alone, so the per-tick
// dump of embody-eval (--dump) is enough to recompute them. docs/accuracy.md defines each one.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "embody/eval/mocap.h"
#include "embody/mocap/contacts.h"

namespace embody::eval {

struct MetricOptions {
  // Foot contact, as core/mocap defines it (contacts.h): the motion database labels frames with the
  // same rule.
  ContactOptions contact;
  double min_step_length_m = 0.05;  // a swing that moves the foot less is not a step
  double latency_window_before_s = 0.3;
  double latency_window_after_s = 1.0;
  // On the floor (foot slide): a foot is on the floor while its lower joint (ankle or toe) is less
  // than floor_height_m above the clip's floor (y = 0 on both bodies), for at least
  // floor_min_run_s; shorter runs (a swing skimming the floor) are not. Height alone, no speed
  // test: a foot that slides along the floor is on it.
  double floor_height_m = 0.05;
  double floor_min_run_s = 0.1;
  // Cadence: a captured touch-down is matched with the nearest unused solved touch-down of the
  // same foot within +-touchdown_window_s.
  double touchdown_window_s = 0.5;
};

// mocap::detect_contacts with the contact fields of `options` (one definition of contact).
FootContacts detect_contacts(const std::vector<JointPositions>& body, double tick_hz,
                             const MetricOptions& options);

// Per foot and tick: on the floor by MetricOptions::floor_height_m and floor_min_run_s.
FootContacts detect_on_floor(const std::vector<JointPositions>& body, double tick_hz,
                             const MetricOptions& options = {});

// Mean horizontal speed (m/s) of each foot's lower joint (ankle or toe, whichever is lower then)
// over the foot-ticks where `on_floor` holds; 0 when there are none. The speed is the central
// difference of that joint over ticks t-1..t+1.
double foot_slide_m_s(const std::vector<JointPositions>& body, const FootContacts& on_floor,
                      double tick_hz);

struct Step {
  int foot = 0;                // 0 left, 1 right
  std::size_t lift_off = 0;    // first tick out of contact
  std::size_t touch_down = 0;  // first tick back in contact
  double length_m = 0.0;       // horizontal travel of the foot
};
std::vector<Step> find_steps(const std::vector<JointPositions>& body, const FootContacts& contacts,
                             const MetricOptions& options = {});

struct ClipMetrics {
  std::size_t ticks = 0;
  double mpjpe_all_cm = 0.0;
  double mpjpe_upper_cm = 0.0;
  double mpjpe_lower_cm = 0.0;
  double mpjpe_feet_cm = 0.0;
  std::array<double, kJointCount> joint_error_cm{};  // mean error of each compared joint
  double mpjve_cm_s = 0.0;
  double jitter_solved_m_s3 = 0.0;
  double jitter_captured_m_s3 = 0.0;
  // Foot slide: each body's feet while that body has them on the floor (detect_on_floor).
  double foot_slide_solved_cm_s = 0.0;
  double foot_slide_captured_cm_s = 0.0;
  double floor_share_solved = 0.0;  // share of foot-ticks on the floor, 0..1
  double floor_share_captured = 0.0;
  // Skating at captured contact: the solved feet's speed while the *captured* foot is in contact
  // (detect_contacts), and the captured feet's own speed then (retarget slide).
  double skate_at_captured_contact_cm_s = 0.0;
  double captured_speed_at_contact_cm_s = 0.0;
  double penetration_mean_cm = 0.0;
  double penetration_max_cm = 0.0;
  double float_cm = 0.0;  // solved foot above ground while the captured is down
  double contact_precision = 0.0;
  double contact_recall = 0.0;
  double contact_f1 = 0.0;
  std::size_t steps_solved = 0;
  std::size_t steps_captured = 0;
  double stance_width_solved_cm = 0.0;
  double stance_width_captured_cm = 0.0;
  double step_latency_ms = 0.0;  // mean over matched captured steps
  std::size_t steps_matched = 0;
  // Cadence: steps (find_steps) per minute of the clip, and |solved - captured|.
  double cadence_solved_spm = 0.0;
  double cadence_captured_spm = 0.0;
  double cadence_error_spm = 0.0;
  // Mean |solved - captured| touch-down time over matched touch-downs (0 when none matched).
  double touchdown_error_ms = 0.0;
  std::size_t touchdowns_matched = 0;
};

ClipMetrics compute_metrics(const std::vector<JointPositions>& captured,
                            const std::vector<JointPositions>& solved, double tick_hz,
                            const MetricOptions& options = {});

// AGRoL's jitter: mean over joints and ticks of |p[t+3] - 3p[t+2] + 3p[t+1] - p[t]| * hz^3.
double jitter_m_s3(const std::vector<JointPositions>& body, double tick_hz);

// Mean of each metric over clips (counts are summed; the step latency and the touch-down error
// are averaged over all matched steps).
ClipMetrics mean_metrics(const std::vector<ClipMetrics>& clips);

}  // namespace embody::eval
