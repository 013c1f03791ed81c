// Captured clips into the match gait's database (capture_database.h).
#include "embody/motion_db/capture_database.h"

#include <algorithm>
#include <array>
#include <filesystem>
#include <system_error>

#include <glm/geometric.hpp>

#include "embody/core/match_features.h"
#include "embody/mocap/bvh.h"
#include "embody/mocap/contacts.h"

namespace embody::motion_db {

using namespace embody::mocap;
namespace {

glm::vec3 to_float(const glm::dvec3& v) {
  return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
}

glm::quat to_float(const glm::dquat& q) {
  return glm::normalize(glm::quat(static_cast<float>(q.w), static_cast<float>(q.x),
                                  static_cast<float>(q.y), static_cast<float>(q.z)));
}

std::string digits_after(std::string_view name, std::string_view prefix) {
  if (!name.starts_with(prefix) || name.size() < prefix.size() + 3) {
    return "";
  }
  const std::string_view d = name.substr(prefix.size(), 3);
  return std::all_of(d.begin(), d.end(), [](char c) { return c >= '0' && c <= '9'; })
             ? std::string(d)
             : "";
}

}  // namespace

std::string subject_of(std::string_view path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string_view name = slash == std::string_view::npos ? path : path.substr(slash + 1);
  std::string s = digits_after(name, "cc_");
  return s.empty() ? digits_after(name, "cmu") : s;
}

void add_capture(const Capture& capture, core::MotionDatabaseBuilder& builder, int group) {
  const std::size_t n = std::min(capture.joints.size(), capture.tracking.size());
  if (n < 2) {
    return;
  }
  const FootContacts contacts = detect_contacts(capture.joints, capture.tick_hz);
  const auto h = static_cast<float>(capture.eye_height_m);
  const auto dt = static_cast<float>(1.0 / capture.tick_hz);
  std::vector<float> features(n * core::kMatchFeatureCount);
  std::vector<core::MatchPose> poses(n);
  core::MatchFeatureHistory history;
  glm::vec3 heading{0.f, 0.f, -1.f};
  for (std::size_t t = 0; t < n; ++t) {
    const TrackedTick& tick = capture.tracking[t];
    const JointPositions& j = capture.joints[t];
    const glm::vec3 hmd = to_float(tick.hmd.position);
    heading = core::hmd_heading(to_float(tick.hmd.rotation), heading);
    const glm::vec3 left = to_float(tick.left.position);
    const glm::vec3 right = to_float(tick.right.position);
    if (t == 0) {
      history.reset(hmd, heading, left, right);
    } else {
      history.push(dt, hmd, heading, left, right);
    }
    const std::array<glm::vec3, 2> ankles = {to_float(j[kLeftAnkle]), to_float(j[kRightAnkle])};
    history.features(h, 0.f, ankles, &features[t * core::kMatchFeatureCount]);

    const glm::vec3 side{-heading.z, 0.f, heading.x};  // the user's right
    const auto to_hs = [&](const glm::vec3& v) {
      return glm::vec3(glm::dot(v, side), v.y, glm::dot(v, heading)) / h;
    };
    const auto limb_hs = [&](CompareJoint joint) {
      const glm::vec3 p = to_float(j[joint]);
      glm::vec3 r = to_hs(p - hmd);
      r.y = p.y / h;  // heights above the floor
      return r;
    };
    core::MatchPose& pose = poses[t];
    pose.pelvis_hs = to_hs(to_float(j[kPelvis]) - hmd);
    // The pelvis faces across its hip joints: forward = (left hip - right hip) x up.
    glm::vec3 forward = glm::cross(to_float(j[kLeftHip] - j[kRightHip]), glm::vec3(0.f, 1.f, 0.f));
    forward = to_hs(forward);
    forward.y = 0.f;
    const float length = glm::length(forward);
    pose.pelvis_forward_hs = length > 1e-6f ? forward / length : glm::vec3(0.f, 0.f, 1.f);
    for (int s = 0; s < 2; ++s) {
      pose.knee_hs[std::size_t(s)] = limb_hs(s == 0 ? kLeftKnee : kRightKnee);
      pose.ankle_hs[std::size_t(s)] = limb_hs(s == 0 ? kLeftAnkle : kRightAnkle);
      pose.toe_hs[std::size_t(s)] = limb_hs(s == 0 ? kLeftToe : kRightToe);
      pose.contact[std::size_t(s)] = contacts[std::size_t(s)][t] ? 1.f : 0.f;
    }
  }
  builder.add_clip(features, poses, group);
}

core::MotionDatabaseStorage build_motion_database(const std::vector<std::string>& paths,
                                                  const std::vector<std::string>& exclude_subjects,
                                                  double tick_hz,
                                                  const core::MatchFeatureWeights& weights,
                                                  std::vector<std::string>* used) {
  std::vector<std::string> files;
  for (const std::string& path : paths) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
      for (const std::string& f : list_bvh_files(path)) {
        files.push_back(f);
      }
    } else {
      files.push_back(path);
    }
  }
  CaptureOptions options;
  options.tick_hz = tick_hz;
  core::MotionDatabaseBuilder builder;
  for (const std::string& file : files) {
    const std::string subject = subject_of(file);
    if (std::find(exclude_subjects.begin(), exclude_subjects.end(), subject) !=
        exclude_subjects.end()) {
      continue;
    }
    // Clips of one subject are one group of the database's familiarity scale.
    const int group = subject.empty() ? -1 : std::stoi(subject);
    add_capture(load_capture(read_bvh_file(file), file, options), builder, group);
    if (used != nullptr) {
      used->push_back(file);
    }
  }
  return builder.build(weights, static_cast<float>(tick_hz));
}

}  // namespace embody::motion_db
