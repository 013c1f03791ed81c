#include "embody/eval/report.h"

#include <algorithm>
#include <cstdio>
#include <string_view>

namespace embody::eval {
namespace {

struct Column {
  const char* header;
  int width;
  int decimals;
};

constexpr Column kColumns[] = {{"all", 6, 1},     {"upper", 6, 1}, {"lower", 6, 1}, {"feet", 6, 1},
                               {"MPJVE", 6, 1},   {"jit", 6, 1},   {"jitGT", 6, 1}, {"slide", 6, 1},
                               {"slGT", 5, 1},    {"skate", 6, 1}, {"skGT", 5, 1},  {"pen", 5, 1},
                               {"float", 5, 1},   {"F1", 5, 2},    {"steps", 7, 0}, {"width", 9, 0},
                               {"cadence", 7, 0}, {"td", 5, 0},    {"lat", 6, 0}};

std::string row(const ClipMetrics& m) {
  char buffer[640];
  std::snprintf(buffer, sizeof buffer,
                "%6.1f %6.1f %6.1f %6.1f %6.1f %6.1f %6.1f %6.1f %5.1f %6.1f %5.1f %5.1f %5.1f "
                "%5.2f %3zu/%-3zu %4.0f/%-4.0f %3.0f/%-3.0f %5.0f %6.0f",
                m.mpjpe_all_cm, m.mpjpe_upper_cm, m.mpjpe_lower_cm, m.mpjpe_feet_cm, m.mpjve_cm_s,
                m.jitter_solved_m_s3, m.jitter_captured_m_s3, m.foot_slide_solved_cm_s,
                m.foot_slide_captured_cm_s, m.skate_at_captured_contact_cm_s,
                m.captured_speed_at_contact_cm_s, m.penetration_mean_cm, m.float_cm, m.contact_f1,
                m.steps_solved, m.steps_captured, m.stance_width_solved_cm,
                m.stance_width_captured_cm, m.cadence_solved_spm, m.cadence_captured_spm,
                m.touchdown_error_ms, m.step_latency_ms);
  return buffer;
}

std::string padded(std::string_view s, std::size_t width) {
  std::string out(s.substr(0, width));
  out.resize(width, ' ');
  return out;
}

}  // namespace

void print_table(std::ostream& out, const std::vector<ClipResult>& results, const std::string& mode,
                 double tick_hz) {
  std::size_t name_width = 4;
  for (const ClipResult& r : results) {
    name_width = std::max(name_width, r.name.size());
  }
  out << "embody-eval: mode " << mode << ", " << tick_hz << " Hz, " << results.size()
      << (results.size() == 1 ? " clip\n" : " clips\n");
  out << padded("clip", name_width);
  for (const Column& c : kColumns) {
    std::string h(c.header);
    out << ' '
        << std::string(static_cast<std::size_t>(c.width) -
                           std::min(h.size(), static_cast<std::size_t>(c.width)),
                       ' ')
        << h;
  }
  out << '\n';
  std::vector<ClipMetrics> all;
  for (const ClipResult& r : results) {
    out << padded(r.name, name_width) << ' ' << row(r.metrics) << '\n';
    all.push_back(r.metrics);
  }
  if (results.size() > 1) {
    out << padded("mean", name_width) << ' ' << row(mean_metrics(all)) << '\n';
  }
  out << "all/upper/lower/feet: MPJPE cm; MPJVE cm/s; jit/jitGT: jitter m/s^3 solved/captured;\n"
         "slide/slGT: foot slide cm/s, each body's feet while it has them on the floor, "
         "solved/captured;\n"
         "skate/skGT: cm/s, solved/captured feet while the captured foot is in contact; pen: mean "
         "ground penetration cm; float: cm;\n"
         "F1: foot contact; steps solved/captured; width: mean stance width cm solved/captured;\n"
         "cadence: steps/min solved/captured; td: touch-down timing error ms; lat: step latency "
         "ms\n";
}

nlohmann::json metrics_json(const ClipMetrics& m) {
  nlohmann::json per_joint = nlohmann::json::object();
  for (std::size_t j = 0; j < kJointCount; ++j) {
    per_joint[std::string(kCompareJointNames[j])] = m.joint_error_cm[j];
  }
  return {{"ticks", m.ticks},
          {"joint_error_cm", per_joint},
          {"mpjpe_all_cm", m.mpjpe_all_cm},
          {"mpjpe_upper_cm", m.mpjpe_upper_cm},
          {"mpjpe_lower_cm", m.mpjpe_lower_cm},
          {"mpjpe_feet_cm", m.mpjpe_feet_cm},
          {"mpjve_cm_s", m.mpjve_cm_s},
          {"jitter_solved_m_s3", m.jitter_solved_m_s3},
          {"jitter_captured_m_s3", m.jitter_captured_m_s3},
          {"foot_slide_solved_cm_s", m.foot_slide_solved_cm_s},
          {"foot_slide_captured_cm_s", m.foot_slide_captured_cm_s},
          {"floor_share_solved", m.floor_share_solved},
          {"floor_share_captured", m.floor_share_captured},
          {"skate_at_captured_contact_cm_s", m.skate_at_captured_contact_cm_s},
          {"captured_speed_at_contact_cm_s", m.captured_speed_at_contact_cm_s},
          {"penetration_mean_cm", m.penetration_mean_cm},
          {"penetration_max_cm", m.penetration_max_cm},
          {"float_cm", m.float_cm},
          {"contact_precision", m.contact_precision},
          {"contact_recall", m.contact_recall},
          {"contact_f1", m.contact_f1},
          {"steps_solved", m.steps_solved},
          {"steps_captured", m.steps_captured},
          {"stance_width_solved_cm", m.stance_width_solved_cm},
          {"stance_width_captured_cm", m.stance_width_captured_cm},
          {"step_latency_ms", m.step_latency_ms},
          {"steps_matched", m.steps_matched},
          {"cadence_solved_spm", m.cadence_solved_spm},
          {"cadence_captured_spm", m.cadence_captured_spm},
          {"cadence_error_spm", m.cadence_error_spm},
          {"touchdown_error_ms", m.touchdown_error_ms},
          {"touchdowns_matched", m.touchdowns_matched}};
}

nlohmann::json results_json(const std::vector<ClipResult>& results, const std::string& mode,
                            double tick_hz) {
  nlohmann::json clips = nlohmann::json::array();
  std::vector<ClipMetrics> all;
  for (const ClipResult& r : results) {
    clips.push_back({{"clip", r.name},
                     {"scheme", std::string(to_string(r.info.scheme))},
                     {"unit", r.info.unit},
                     {"metres_per_unit", r.info.metres_per_unit},
                     {"dropped_tpose", r.info.dropped_tpose},
                     {"floor_y_m", r.info.floor_y_m},
                     {"stature_m", r.info.stature_m},
                     {"eye_height_m", r.eye_height_m},
                     {"source_fps", r.info.source_fps},
                     {"source_frames", r.info.source_frames},
                     {"metrics", metrics_json(r.metrics)}});
    all.push_back(r.metrics);
  }
  return {{"mode", mode},
          {"tick_hz", tick_hz},
          {"clips", clips},
          {"mean", metrics_json(mean_metrics(all))}};
}

void write_dump(std::ostream& out, const std::vector<ClipResult>& results, double tick_hz) {
  out << "clip,tick,t_s";
  for (const char* body : {"cap", "sol"}) {
    for (std::string_view joint : kCompareJointNames) {
      for (const char* axis : {"x", "y", "z"}) {
        out << ',' << body << '_' << joint << '_' << axis;
      }
    }
  }
  // What the solver was given: position (m) and orientation (unit quaternion w, x, y, z) of the
  // HMD and both controllers, world space.
  for (const char* device : {"hmd", "left", "right"}) {
    for (const char* field : {"x", "y", "z", "qw", "qx", "qy", "qz"}) {
      out << ',' << device << '_' << field;
    }
  }
  out << '\n';
  char buffer[96];
  for (const ClipResult& r : results) {
    // The three are one per tick of the same capture.
    const std::size_t n = std::min({r.captured.size(), r.solved.size(), r.tracking.size()});
    for (std::size_t t = 0; t < n; ++t) {
      std::snprintf(buffer, sizeof buffer, ",%zu,%.6f", t, static_cast<double>(t) / tick_hz);
      out << r.name << buffer;
      for (const std::vector<JointPositions>* body : {&r.captured, &r.solved}) {
        for (const glm::dvec3& p : (*body)[t]) {
          std::snprintf(buffer, sizeof buffer, ",%.5f,%.5f,%.5f", p.x, p.y, p.z);
          out << buffer;
        }
      }
      const TrackedTick& tick = r.tracking[t];
      for (const DevicePose* d : {&tick.hmd, &tick.left, &tick.right}) {
        std::snprintf(buffer, sizeof buffer, ",%.5f,%.5f,%.5f,%.6f,%.6f,%.6f,%.6f", d->position.x,
                      d->position.y, d->position.z, d->rotation.w, d->rotation.x, d->rotation.y,
                      d->rotation.z);
        out << buffer;
      }
      out << '\n';
    }
  }
}

}  // namespace embody::eval
