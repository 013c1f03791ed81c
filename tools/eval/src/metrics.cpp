#include "embody/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace embody::eval {
namespace {

constexpr std::size_t kAnkle[2] = {kLeftAnkle, kRightAnkle};
constexpr std::size_t kToe[2] = {kLeftToe, kRightToe};

double horizontal_length(glm::dvec3 v) {
  return std::sqrt(v.x * v.x + v.z * v.z);
}

glm::dvec3 foot_point(const JointPositions& p, int foot) {
  return 0.5 * (p[kAnkle[foot]] + p[kToe[foot]]);
}

// The joint's resting height: the 10th percentile of its height over the first second.
double rest_height(const std::vector<JointPositions>& body, std::size_t joint, double tick_hz) {
  const std::size_t n = std::clamp<std::size_t>(static_cast<std::size_t>(tick_hz), 1, body.size());
  std::vector<double> y(n);
  for (std::size_t t = 0; t < n; ++t) {
    y[t] = body[t][joint].y;
  }
  const std::size_t k = n / 10;
  std::nth_element(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(k), y.end());
  return y[k];
}

double lateral_width(const JointPositions& p) {
  glm::dvec3 lateral = p[kLeftHip] - p[kRightHip];
  lateral.y = 0.0;
  const double n = glm::length(lateral);
  glm::dvec3 feet = p[kLeftAnkle] - p[kRightAnkle];
  feet.y = 0.0;
  return n > 1e-9 ? std::abs(glm::dot(feet, lateral / n)) : glm::length(feet);
}

double mean_stance_width(const std::vector<JointPositions>& body, const FootContacts& contacts) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t t = 0; t < body.size(); ++t) {
    if (contacts[0][t] && contacts[1][t]) {
      sum += lateral_width(body[t]);
      ++n;
    }
  }
  if (n == 0) {
    for (const JointPositions& p : body) {
      sum += lateral_width(p);
      ++n;
    }
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

double safe_ratio(double a, double b) {
  return b > 0.0 ? a / b : 0.0;
}

// The lower of the foot's two joints at tick t.
std::size_t lower_joint(const JointPositions& p, int foot) {
  return p[kToe[foot]].y <= p[kAnkle[foot]].y ? kToe[foot] : kAnkle[foot];
}

// Each captured touch-down matched with the nearest unused solved touch-down of the same foot
// within +-window; returns the sum of |dt| (s) and the number matched.
std::pair<double, std::size_t> match_touchdowns(const std::vector<Step>& captured,
                                                const std::vector<Step>& solved, double tick_hz,
                                                double window_s) {
  std::vector<bool> used(solved.size(), false);
  double sum = 0.0;
  std::size_t matched = 0;
  for (const Step& g : captured) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_i = solved.size();
    for (std::size_t i = 0; i < solved.size(); ++i) {
      if (used[i] || solved[i].foot != g.foot) {
        continue;
      }
      const double dt =
          std::abs(static_cast<double>(solved[i].touch_down) - static_cast<double>(g.touch_down)) /
          tick_hz;
      if (dt <= window_s && dt < best) {
        best = dt;
        best_i = i;
      }
    }
    if (best_i < solved.size()) {
      used[best_i] = true;
      sum += best;
      ++matched;
    }
  }
  return {sum, matched};
}

}  // namespace

FootContacts detect_on_floor(const std::vector<JointPositions>& body, double tick_hz,
                             const MetricOptions& options) {
  FootContacts on_floor;
  const auto min_run = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::lround(options.floor_min_run_s * tick_hz)));
  for (int foot = 0; foot < 2; ++foot) {
    std::vector<bool>& f = on_floor[static_cast<std::size_t>(foot)];
    f.resize(body.size());
    for (std::size_t t = 0; t < body.size(); ++t) {
      f[t] = std::min(body[t][kAnkle[foot]].y, body[t][kToe[foot]].y) < options.floor_height_m;
    }
    remove_short_runs(f, min_run, true);
  }
  return on_floor;
}

double foot_slide_m_s(const std::vector<JointPositions>& body, const FootContacts& on_floor,
                      double tick_hz) {
  double sum = 0.0;
  std::size_t n = 0;
  for (int foot = 0; foot < 2; ++foot) {
    const std::vector<bool>& f = on_floor[static_cast<std::size_t>(foot)];
    for (std::size_t t = 0; t < std::min(f.size(), body.size()); ++t) {
      if (f[t]) {
        sum += horizontal_speed(body, t, lower_joint(body[t], foot), tick_hz);
        ++n;
      }
    }
  }
  return safe_ratio(sum, static_cast<double>(n));
}

FootContacts detect_contacts(const std::vector<JointPositions>& body, double tick_hz,
                             const MetricOptions& options) {
  return mocap::detect_contacts(body, tick_hz, options.contact);
}

std::vector<Step> find_steps(const std::vector<JointPositions>& body, const FootContacts& contacts,
                             const MetricOptions& options) {
  std::vector<Step> steps;
  for (int foot = 0; foot < 2; ++foot) {
    const std::vector<bool>& c = contacts[static_cast<std::size_t>(foot)];
    std::size_t t = 1;
    while (t < c.size()) {
      if (c[t - 1] && !c[t]) {
        std::size_t down = t;
        while (down < c.size() && !c[down]) {
          ++down;
        }
        if (down < c.size()) {
          Step step;
          step.foot = foot;
          step.lift_off = t;
          step.touch_down = down;
          step.length_m =
              horizontal_length(foot_point(body[down], foot) - foot_point(body[t - 1], foot));
          if (step.length_m >= options.min_step_length_m) {
            steps.push_back(step);
          }
        }
        t = down;
      } else {
        ++t;
      }
    }
  }
  std::sort(steps.begin(), steps.end(),
            [](const Step& a, const Step& b) { return a.lift_off < b.lift_off; });
  return steps;
}

double jitter_m_s3(const std::vector<JointPositions>& body, double tick_hz) {
  if (body.size() < 4) {
    return 0.0;
  }
  double sum = 0.0;
  for (std::size_t t = 0; t + 3 < body.size(); ++t) {
    for (std::size_t j = 0; j < kJointCount; ++j) {
      const glm::dvec3 d3 =
          body[t + 3][j] - 3.0 * body[t + 2][j] + 3.0 * body[t + 1][j] - body[t][j];
      sum += glm::length(d3);
    }
  }
  return sum * tick_hz * tick_hz * tick_hz / static_cast<double>((body.size() - 3) * kJointCount);
}

ClipMetrics compute_metrics(const std::vector<JointPositions>& captured,
                            const std::vector<JointPositions>& solved, double tick_hz,
                            const MetricOptions& options) {
  ClipMetrics m;
  const std::size_t n = std::min(captured.size(), solved.size());
  m.ticks = n;
  if (n == 0) {
    return m;
  }
  const std::vector<JointPositions> gt(captured.begin(),
                                       captured.begin() + static_cast<std::ptrdiff_t>(n));
  const std::vector<JointPositions> sv(solved.begin(),
                                       solved.begin() + static_cast<std::ptrdiff_t>(n));

  double all = 0.0, upper = 0.0, lower = 0.0, feet = 0.0;
  std::size_t n_upper = 0, n_lower = 0, n_feet = 0;
  for (std::size_t j = 0; j < kJointCount; ++j) {
    n_upper += is_upper_body(j) ? 1 : 0;
    n_lower += is_lower_body(j) ? 1 : 0;
    n_feet += is_foot(j) ? 1 : 0;
  }
  for (std::size_t t = 0; t < n; ++t) {
    for (std::size_t j = 0; j < kJointCount; ++j) {
      const double e = glm::length(sv[t][j] - gt[t][j]);
      m.joint_error_cm[j] += 100.0 * e / static_cast<double>(n);
      all += e;
      upper += is_upper_body(j) ? e : 0.0;
      lower += is_lower_body(j) ? e : 0.0;
      feet += is_foot(j) ? e : 0.0;
    }
  }
  const auto dn = static_cast<double>(n);
  m.mpjpe_all_cm = 100.0 * all / (dn * static_cast<double>(kJointCount));
  m.mpjpe_upper_cm = 100.0 * upper / (dn * static_cast<double>(n_upper));
  m.mpjpe_lower_cm = 100.0 * lower / (dn * static_cast<double>(n_lower));
  m.mpjpe_feet_cm = 100.0 * feet / (dn * static_cast<double>(n_feet));

  if (n >= 2) {
    double sum = 0.0;
    for (std::size_t t = 1; t < n; ++t) {
      for (std::size_t j = 0; j < kJointCount; ++j) {
        const glm::dvec3 v_sv = (sv[t][j] - sv[t - 1][j]) * tick_hz;
        const glm::dvec3 v_gt = (gt[t][j] - gt[t - 1][j]) * tick_hz;
        sum += glm::length(v_sv - v_gt);
      }
    }
    m.mpjve_cm_s = 100.0 * sum / (static_cast<double>(n - 1) * static_cast<double>(kJointCount));
  }
  m.jitter_solved_m_s3 = jitter_m_s3(sv, tick_hz);
  m.jitter_captured_m_s3 = jitter_m_s3(gt, tick_hz);

  const FootContacts gt_contacts = detect_contacts(gt, tick_hz, options);
  const FootContacts sv_contacts = detect_contacts(sv, tick_hz, options);

  // Skating, float and penetration, per foot and tick.
  double skate = 0.0, skate_gt = 0.0, floating = 0.0, penetration = 0.0;
  std::size_t contact_ticks = 0;
  std::size_t tp = 0, fp = 0, fn = 0;
  for (int foot = 0; foot < 2; ++foot) {
    const auto f = static_cast<std::size_t>(foot);
    const double ankle_rest = rest_height(sv, kAnkle[foot], tick_hz);
    const double toe_rest = rest_height(sv, kToe[foot], tick_hz);
    for (std::size_t t = 0; t < n; ++t) {
      const double sole =
          std::min(sv[t][kAnkle[foot]].y - ankle_rest, sv[t][kToe[foot]].y - toe_rest);
      penetration += std::max(0.0, -sole);
      m.penetration_max_cm = std::max(m.penetration_max_cm, 100.0 * std::max(0.0, -sole));
      if (gt_contacts[f][t]) {
        ++contact_ticks;
        floating += std::max(0.0, sole);
        if (t > 0) {
          skate +=
              horizontal_length(foot_point(sv[t], foot) - foot_point(sv[t - 1], foot)) * tick_hz;
          skate_gt +=
              horizontal_length(foot_point(gt[t], foot) - foot_point(gt[t - 1], foot)) * tick_hz;
        }
      }
      tp += gt_contacts[f][t] && sv_contacts[f][t] ? 1 : 0;
      fp += !gt_contacts[f][t] && sv_contacts[f][t] ? 1 : 0;
      fn += gt_contacts[f][t] && !sv_contacts[f][t] ? 1 : 0;
    }
  }
  m.skate_at_captured_contact_cm_s = 100.0 * safe_ratio(skate, static_cast<double>(contact_ticks));
  m.captured_speed_at_contact_cm_s =
      100.0 * safe_ratio(skate_gt, static_cast<double>(contact_ticks));

  const FootContacts gt_floor = detect_on_floor(gt, tick_hz, options);
  const FootContacts sv_floor = detect_on_floor(sv, tick_hz, options);
  m.foot_slide_captured_cm_s = 100.0 * foot_slide_m_s(gt, gt_floor, tick_hz);
  m.foot_slide_solved_cm_s = 100.0 * foot_slide_m_s(sv, sv_floor, tick_hz);
  const auto share = [&](const FootContacts& f) {
    const auto count =
        std::count(f[0].begin(), f[0].end(), true) + std::count(f[1].begin(), f[1].end(), true);
    return static_cast<double>(count) / (2.0 * dn);
  };
  m.floor_share_captured = share(gt_floor);
  m.floor_share_solved = share(sv_floor);
  m.float_cm = 100.0 * safe_ratio(floating, static_cast<double>(contact_ticks));
  m.penetration_mean_cm = 100.0 * penetration / (2.0 * dn);
  m.contact_precision = safe_ratio(static_cast<double>(tp), static_cast<double>(tp + fp));
  m.contact_recall = safe_ratio(static_cast<double>(tp), static_cast<double>(tp + fn));
  m.contact_f1 = safe_ratio(2.0 * m.contact_precision * m.contact_recall,
                            m.contact_precision + m.contact_recall);

  const std::vector<Step> gt_steps = find_steps(gt, gt_contacts, options);
  const std::vector<Step> sv_steps = find_steps(sv, sv_contacts, options);
  m.steps_captured = gt_steps.size();
  m.steps_solved = sv_steps.size();
  m.stance_width_captured_cm = 100.0 * mean_stance_width(gt, gt_contacts);
  m.stance_width_solved_cm = 100.0 * mean_stance_width(sv, sv_contacts);

  // Latency: each captured lift-off is matched with the nearest solved lift-off of the same foot
  // inside [-before, +after]; each solved step is used at most once.
  std::vector<bool> used(sv_steps.size(), false);
  double latency = 0.0;
  for (const Step& g : gt_steps) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_i = sv_steps.size();
    for (std::size_t i = 0; i < sv_steps.size(); ++i) {
      if (used[i] || sv_steps[i].foot != g.foot) {
        continue;
      }
      const double dt =
          (static_cast<double>(sv_steps[i].lift_off) - static_cast<double>(g.lift_off)) / tick_hz;
      if (dt >= -options.latency_window_before_s && dt <= options.latency_window_after_s &&
          std::abs(dt) < std::abs(best)) {
        best = dt;
        best_i = i;
      }
    }
    if (best_i < sv_steps.size()) {
      used[best_i] = true;
      latency += best;
      ++m.steps_matched;
    }
  }
  m.step_latency_ms = 1000.0 * safe_ratio(latency, static_cast<double>(m.steps_matched));

  const double minutes = dn / tick_hz / 60.0;
  m.cadence_captured_spm = static_cast<double>(gt_steps.size()) / minutes;
  m.cadence_solved_spm = static_cast<double>(sv_steps.size()) / minutes;
  m.cadence_error_spm = std::abs(m.cadence_solved_spm - m.cadence_captured_spm);
  const auto [touchdown_sum_s, matched] =
      match_touchdowns(gt_steps, sv_steps, tick_hz, options.touchdown_window_s);
  m.touchdowns_matched = matched;
  m.touchdown_error_ms = 1000.0 * safe_ratio(touchdown_sum_s, static_cast<double>(matched));
  return m;
}

ClipMetrics mean_metrics(const std::vector<ClipMetrics>& clips) {
  ClipMetrics m;
  if (clips.empty()) {
    return m;
  }
  const auto n = static_cast<double>(clips.size());
  double latency_sum = 0.0;
  double touchdown_sum = 0.0;
  for (const ClipMetrics& c : clips) {
    m.ticks += c.ticks;
    m.mpjpe_all_cm += c.mpjpe_all_cm / n;
    m.mpjpe_upper_cm += c.mpjpe_upper_cm / n;
    m.mpjpe_lower_cm += c.mpjpe_lower_cm / n;
    m.mpjpe_feet_cm += c.mpjpe_feet_cm / n;
    for (std::size_t j = 0; j < kJointCount; ++j) {
      m.joint_error_cm[j] += c.joint_error_cm[j] / n;
    }
    m.mpjve_cm_s += c.mpjve_cm_s / n;
    m.jitter_solved_m_s3 += c.jitter_solved_m_s3 / n;
    m.jitter_captured_m_s3 += c.jitter_captured_m_s3 / n;
    m.foot_slide_solved_cm_s += c.foot_slide_solved_cm_s / n;
    m.foot_slide_captured_cm_s += c.foot_slide_captured_cm_s / n;
    m.floor_share_solved += c.floor_share_solved / n;
    m.floor_share_captured += c.floor_share_captured / n;
    m.skate_at_captured_contact_cm_s += c.skate_at_captured_contact_cm_s / n;
    m.captured_speed_at_contact_cm_s += c.captured_speed_at_contact_cm_s / n;
    m.cadence_solved_spm += c.cadence_solved_spm / n;
    m.cadence_captured_spm += c.cadence_captured_spm / n;
    m.cadence_error_spm += c.cadence_error_spm / n;
    touchdown_sum += c.touchdown_error_ms * static_cast<double>(c.touchdowns_matched);
    m.touchdowns_matched += c.touchdowns_matched;
    m.penetration_mean_cm += c.penetration_mean_cm / n;
    m.penetration_max_cm = std::max(m.penetration_max_cm, c.penetration_max_cm);
    m.float_cm += c.float_cm / n;
    m.contact_precision += c.contact_precision / n;
    m.contact_recall += c.contact_recall / n;
    m.contact_f1 += c.contact_f1 / n;
    m.steps_solved += c.steps_solved;
    m.steps_captured += c.steps_captured;
    m.stance_width_solved_cm += c.stance_width_solved_cm / n;
    m.stance_width_captured_cm += c.stance_width_captured_cm / n;
    latency_sum += c.step_latency_ms * static_cast<double>(c.steps_matched);
    m.steps_matched += c.steps_matched;
  }
  m.step_latency_ms = safe_ratio(latency_sum, static_cast<double>(m.steps_matched));
  m.touchdown_error_ms = safe_ratio(touchdown_sum, static_cast<double>(m.touchdowns_matched));
  return m;
}

}  // namespace embody::eval
