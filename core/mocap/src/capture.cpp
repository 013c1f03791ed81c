#include "embody/mocap/capture.h"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace embody::mocap {

const std::array<std::string_view, kJointCount> kCompareJointNames = {
    "pelvis",    "leftHip",    "rightHip",  "leftKnee",     "rightKnee",
    "leftAnkle", "rightAnkle", "leftToe",   "rightToe",     "spine",
    "chest",     "neck",       "head",      "leftShoulder", "rightShoulder",
    "leftElbow", "rightElbow", "leftWrist", "rightWrist"};

bool is_lower_body(std::size_t joint) {
  return joint <= kRightToe;
}
bool is_upper_body(std::size_t joint) {
  return joint >= kSpine && joint < kJointCount;
}
bool is_foot(std::size_t joint) {
  return joint >= kLeftAnkle && joint <= kRightToe;
}

std::string_view to_string(NamingScheme scheme) {
  switch (scheme) {
    case NamingScheme::kMb:
      return "MB";
    case NamingScheme::kMax:
      return "MAX";
    case NamingScheme::kCc3:
      return "CC3";
  }
  return "?";
}

glm::dvec3 point_along(const std::vector<glm::dvec3>& polyline, double fraction) {
  if (polyline.empty()) {
    return glm::dvec3(0.0);
  }
  double total = 0.0;
  for (std::size_t i = 1; i < polyline.size(); ++i) {
    total += glm::length(polyline[i] - polyline[i - 1]);
  }
  if (total <= 0.0) {
    return polyline.front();
  }
  double remaining = std::clamp(fraction, 0.0, 1.0) * total;
  for (std::size_t i = 1; i < polyline.size(); ++i) {
    const double segment = glm::length(polyline[i] - polyline[i - 1]);
    if (remaining <= segment && segment > 0.0) {
      return glm::mix(polyline[i - 1], polyline[i], remaining / segment);
    }
    remaining -= segment;
  }
  return polyline.back();
}

namespace {

// Indices of the joints a clip is read through, for one naming scheme.
struct RoleMap {
  int left_thigh = -1, right_thigh = -1, left_knee = -1, right_knee = -1;
  int left_ankle = -1, right_ankle = -1, left_toe = -1, right_toe = -1;
  int neck = -1, head = -1, head_top = -1, left_eye = -1, right_eye = -1;
  int left_shoulder = -1, right_shoulder = -1, left_elbow = -1, right_elbow = -1;
  int left_wrist = -1, right_wrist = -1;
  std::vector<int> trunk;  // where the legs branch off ... neck, along the parent chain
};

// Joint names in RoleMap order: thighs, knees, ankles, toes, neck, head, shoulders (upper arms),
// elbows, wrists (each left then right), then the optional left and right eyes.
struct SchemeNames {
  const char* names[18];
};

constexpr SchemeNames kMbNames = {{"LeftUpLeg", "RightUpLeg", "LeftLeg", "RightLeg", "LeftFoot",
                                   "RightFoot", "LeftToeBase", "RightToeBase", "Neck", "Head",
                                   "LeftArm", "RightArm", "LeftForeArm", "RightForeArm", "LeftHand",
                                   "RightHand", nullptr, nullptr}};
constexpr SchemeNames kMaxNames = {{"LeftHip", "RightHip", "LeftKnee", "RightKnee", "LeftAnkle",
                                    "RightAnkle", "LeftToe", "RightToe", "Neck", "Head",
                                    "LeftShoulder", "RightShoulder", "LeftElbow", "RightElbow",
                                    "LeftWrist", "RightWrist", nullptr, nullptr}};
constexpr SchemeNames kCc3Names = {
    {"CC_Base_L_Thigh", "CC_Base_R_Thigh", "CC_Base_L_Calf", "CC_Base_R_Calf", "CC_Base_L_Foot",
     "CC_Base_R_Foot", "CC_Base_L_ToeBase", "CC_Base_R_ToeBase", "CC_Base_NeckTwist01",
     "CC_Base_Head", "CC_Base_L_Upperarm", "CC_Base_R_Upperarm", "CC_Base_L_Forearm",
     "CC_Base_R_Forearm", "CC_Base_L_Hand", "CC_Base_R_Hand", "CC_Base_L_Eye", "CC_Base_R_Eye"}};

RoleMap map_roles(const BvhClip& clip, NamingScheme scheme, const std::string& name) {
  const SchemeNames& names = scheme == NamingScheme::kMb    ? kMbNames
                             : scheme == NamingScheme::kMax ? kMaxNames
                                                            : kCc3Names;
  RoleMap map;
  int* const required[] = {
      &map.left_thigh, &map.right_thigh, &map.left_knee,     &map.right_knee,
      &map.left_ankle, &map.right_ankle, &map.left_toe,      &map.right_toe,
      &map.neck,       &map.head,        &map.left_shoulder, &map.right_shoulder,
      &map.left_elbow, &map.right_elbow, &map.left_wrist,    &map.right_wrist};
  for (std::size_t i = 0; i < std::size(required); ++i) {
    *required[i] = clip.find(names.names[i]);
    if (*required[i] < 0) {
      throw BvhError(name + ": the " + std::string(to_string(scheme)) +
                     " skeleton has no joint named '" + names.names[i] + "'");
    }
  }
  if (names.names[16] != nullptr) {
    map.left_eye = clip.find(names.names[16]);
    map.right_eye = clip.find(names.names[17]);
  }
  map.head_top = clip.find(clip.joints[static_cast<std::size_t>(map.head)].name + "_End");
  // The trunk starts where the legs branch off it (the nearest joint above the neck that is also
  // above the left thigh), not at the root: a converter's root may sit on the floor (Reallusion's
  // RL_BoneRoot), and a spine measured along a chain through it would dip to the floor and back.
  const auto above_thigh = [&](int j) {
    for (int a = map.left_thigh; a >= 0; a = clip.joints[static_cast<std::size_t>(a)].parent) {
      if (a == j) {
        return true;
      }
    }
    return false;
  };
  for (int j = map.neck; j >= 0; j = clip.joints[static_cast<std::size_t>(j)].parent) {
    map.trunk.insert(map.trunk.begin(), j);
    if (above_thigh(j)) {
      break;
    }
  }
  return map;
}

glm::dvec3 horizontal(glm::dvec3 v) {
  return {v.x, 0.0, v.z};
}

// A frame from a forward and an up direction, OpenXR style: x right, y up, -z forward.
glm::dmat3 frame_from(glm::dvec3 forward, glm::dvec3 up) {
  const glm::dvec3 z = -glm::normalize(forward);
  const glm::dvec3 x = glm::normalize(glm::cross(up, z));
  const glm::dvec3 y = glm::cross(z, x);
  return glm::dmat3(x, y, z);
}

struct FrameSample {
  JointPositions joints;
  glm::dvec3 hmd_position, left_position, right_position;
  glm::dquat hmd_rotation, left_rotation, right_rotation;
};

}  // namespace

NamingScheme detect_scheme(const BvhClip& clip, const std::string& name) {
  if (clip.find("CC_Base_Hip") >= 0 || clip.find("CC_Base_L_Thigh") >= 0) {
    return NamingScheme::kCc3;
  }
  if (clip.find("LeftUpLeg") >= 0) {
    return NamingScheme::kMb;
  }
  if (clip.find("LeftHip") >= 0 && clip.find("LeftKnee") >= 0) {
    return NamingScheme::kMax;
  }
  throw BvhError(name +
                 ": unknown joint names; expected the CMU MB (LeftUpLeg...), MAX (LeftHip, "
                 "LeftKnee...) or CC3 (CC_Base_...) naming, see data/mocap/README.md");
}

bool has_leading_tpose(const BvhClip& clip, NamingScheme scheme) {
  // A converter's frame 0 (the bind pose: a T-pose, or arms down in another stance) is left
  // abruptly: the body's shape, root-relative, changes far more from frame 0 to 1 than between
  // any of the next frames. A held pose or real motion at frame 0 changes smoothly.
  if (clip.frame_count < 3) {
    return false;
  }
  const RoleMap map = map_roles(clip, scheme, "clip");
  const std::size_t n = std::min<std::size_t>(clip.frame_count, 6);
  std::vector<Pose> poses(n);
  for (std::size_t f = 0; f < n; ++f) {
    forward_kinematics(clip, f, poses[f]);
  }
  const auto shape_change = [&](const Pose& a, const Pose& b) {
    double sum = 0.0;
    for (std::size_t j = 0; j < a.position.size(); ++j) {
      sum += glm::length((a.position[j] - a.position[0]) - (b.position[j] - b.position[0]));
    }
    return sum / static_cast<double>(a.position.size());
  };
  double later = 0.0;
  for (std::size_t f = 1; f + 1 < n; ++f) {
    later = std::max(later, shape_change(poses[f], poses[f + 1]));
  }
  const auto at = [&](int j) { return poses[0].position[static_cast<std::size_t>(j)]; };
  const double leg = glm::length(at(map.left_thigh) - at(map.left_knee)) +
                     glm::length(at(map.left_knee) - at(map.left_ankle));
  const double first = shape_change(poses[0], poses[1]);
  return first > 4.0 * later && first > 0.02 * leg;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) {
    return 0.0;
  }
  std::sort(values.begin(), values.end());
  const double index = std::clamp(p, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(index));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (values[hi] - values[lo]) * (index - static_cast<double>(lo));
}

DevicePose controller_from_wrist(const DevicePose& wrist, double grip_to_wrist_m) {
  DevicePose grip = wrist;
  grip.position = wrist.position - wrist.rotation * glm::dvec3(0.0, 0.0, grip_to_wrist_m);
  return grip;
}

Capture load_capture(BvhClip clip, const std::string& name, const CaptureOptions& options) {
  if (clip.frame_count < 2) {
    throw BvhError(name + ": needs at least two frames of motion");
  }
  if (!(options.tick_hz > 0.0)) {
    throw BvhError(name + ": the tick rate must be positive");
  }
  Capture capture;
  capture.name = name;
  capture.tick_hz = options.tick_hz;
  CaptureInfo& info = capture.info;
  info.scheme = detect_scheme(clip, name);
  const RoleMap map = map_roles(clip, info.scheme, name);
  info.dropped_tpose = has_leading_tpose(clip, info.scheme);
  if (info.dropped_tpose) {
    clip.drop_leading_frames(1);
  }
  info.source_frames = clip.frame_count;
  info.source_fps = 1.0 / clip.frame_time_s;

  std::vector<Pose> poses(clip.frame_count);
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    forward_kinematics(clip, f, poses[f]);
  }
  const auto at = [&](std::size_t f, int j) {
    return poses[f].position[static_cast<std::size_t>(j)];
  };
  const auto rot = [&](std::size_t f, int j) {
    return poses[f].rotation[static_cast<std::size_t>(j)];
  };
  const auto lowest_foot = [&](std::size_t f) {
    return std::min({at(f, map.left_toe).y, at(f, map.right_toe).y, at(f, map.left_ankle).y,
                     at(f, map.right_ankle).y});
  };

  // Units from the standing height: the head joint's height above the lowest foot joint, tallest
  // frame. A human's is 0.7-2.6 m, whatever the unit.
  double head_height = 0.0;
  double top_height = 0.0;
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    head_height = std::max(head_height, at(f, map.head).y - lowest_foot(f));
    const int top = map.head_top >= 0 ? map.head_top : map.head;
    top_height = std::max(top_height, at(f, top).y - lowest_foot(f));
  }
  if (head_height >= 0.7 && head_height <= 2.6) {
    info.unit = "m";
    info.metres_per_unit = 1.0;
  } else if (head_height >= 70.0 && head_height <= 260.0) {
    info.unit = "cm";
    info.metres_per_unit = 0.01;
  } else if (head_height >= 0.7 / 0.056444 && head_height <= 2.6 / 0.056444) {
    info.unit = "CMU units";
    info.metres_per_unit = 0.0254 / 0.45;
  } else {
    throw BvhError(name + ": the head stands " + std::to_string(head_height) +
                   " units above the feet, not a human height in m, cm or CMU units");
  }
  const double k = info.metres_per_unit;
  info.stature_m = top_height * k;

  // Floor: a low percentile of the lower toe joint over the clip (the toe joints rest on the
  // ground whenever a foot is flat; a percentile ignores the odd frame of foot penetration).
  std::vector<double> toe_heights(clip.frame_count);
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    toe_heights[f] = std::min(at(f, map.left_toe).y, at(f, map.right_toe).y) * k;
  }
  info.floor_y_m = percentile(toe_heights, 0.02);
  const glm::dvec3 floor_shift(0.0, info.floor_y_m, 0.0);

  // Headset and controller frames: each follows its joint's rotation, with a constant offset
  // chosen so that at the first frame the HMD looks where the head faces, level, and each
  // controller's -Z runs along the forearm.
  const glm::dvec3 up(0.0, 1.0, 0.0);
  // The head's facing at the first frame: perpendicular to the eye line where there are eyes,
  // otherwise to the shoulder line (MB, MAX), horizontal.
  const bool has_eyes = map.left_eye >= 0 && map.right_eye >= 0;
  const glm::dvec3 across0 = has_eyes ? at(0, map.left_eye) - at(0, map.right_eye)
                                      : at(0, map.left_shoulder) - at(0, map.right_shoulder);
  glm::dvec3 forward0 = horizontal(glm::cross(across0, up));
  if (glm::length(forward0) < 1e-9) {
    forward0 = glm::dvec3(0.0, 0.0, -1.0);
  }
  const glm::dvec3 right0 = glm::normalize(glm::cross(forward0, up));
  const glm::dmat3 head_to_hmd = glm::transpose(rot(0, map.head)) * frame_from(forward0, up);
  const auto controller_offset = [&](int elbow, int wrist) {
    const glm::dvec3 along = at(0, wrist) - at(0, elbow);
    const glm::dvec3 z = -glm::normalize(along);
    glm::dvec3 x = right0 - glm::dot(right0, z) * z;
    if (glm::length(x) < 1e-6) {
      x = glm::cross(up, z);
    }
    x = glm::normalize(x);
    const glm::dmat3 controller(x, glm::cross(z, x), z);
    return glm::transpose(rot(0, wrist)) * controller;
  };
  const glm::dmat3 left_offset = controller_offset(map.left_elbow, map.left_wrist);
  const glm::dmat3 right_offset = controller_offset(map.right_elbow, map.right_wrist);

  std::vector<FrameSample> samples(clip.frame_count);
  std::vector<glm::dvec3> trunk;
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    FrameSample& s = samples[f];
    const auto m = [&](int j) { return at(f, j) * k - floor_shift; };
    JointPositions& p = s.joints;
    p[kLeftHip] = m(map.left_thigh);
    p[kRightHip] = m(map.right_thigh);
    p[kPelvis] = 0.5 * (p[kLeftHip] + p[kRightHip]);
    p[kLeftKnee] = m(map.left_knee);
    p[kRightKnee] = m(map.right_knee);
    p[kLeftAnkle] = m(map.left_ankle);
    p[kRightAnkle] = m(map.right_ankle);
    p[kLeftToe] = m(map.left_toe);
    p[kRightToe] = m(map.right_toe);
    p[kNeck] = m(map.neck);
    p[kHead] = m(map.head);
    p[kLeftShoulder] = m(map.left_shoulder);
    p[kRightShoulder] = m(map.right_shoulder);
    p[kLeftElbow] = m(map.left_elbow);
    p[kRightElbow] = m(map.right_elbow);
    p[kLeftWrist] = m(map.left_wrist);
    p[kRightWrist] = m(map.right_wrist);
    trunk.assign(1, p[kPelvis]);
    for (int j : map.trunk) {
      trunk.push_back(m(j));
    }
    p[kSpine] = point_along(trunk, 1.0 / 3.0);
    p[kChest] = point_along(trunk, 2.0 / 3.0);

    const glm::dmat3 hmd = rot(f, map.head) * head_to_hmd;
    s.hmd_rotation = glm::normalize(glm::quat_cast(hmd));
    if (has_eyes) {
      s.hmd_position = 0.5 * (m(map.left_eye) + m(map.right_eye));
    } else {
      s.hmd_position = p[kHead] + hmd * options.eye_offset_hmd_m;
    }
    s.left_position = p[kLeftWrist];
    s.right_position = p[kRightWrist];
    s.left_rotation = glm::normalize(glm::quat_cast(rot(f, map.left_wrist) * left_offset));
    s.right_rotation = glm::normalize(glm::quat_cast(rot(f, map.right_wrist) * right_offset));
  }

  // Resample to the tick rate: positions linearly, rotations by slerp.
  const double duration = static_cast<double>(clip.frame_count - 1) * clip.frame_time_s;
  const auto ticks = static_cast<std::size_t>(std::floor(duration * options.tick_hz + 1e-9)) + 1;
  capture.joints.resize(ticks);
  capture.tracking.resize(ticks);
  for (std::size_t t = 0; t < ticks; ++t) {
    const double time = static_cast<double>(t) / options.tick_hz;
    const double u = time / clip.frame_time_s;
    const std::size_t i0 = std::min(static_cast<std::size_t>(std::floor(u)), clip.frame_count - 1);
    const std::size_t i1 = std::min(i0 + 1, clip.frame_count - 1);
    const double a = std::clamp(u - static_cast<double>(i0), 0.0, 1.0);
    const FrameSample& s0 = samples[i0];
    const FrameSample& s1 = samples[i1];
    for (std::size_t j = 0; j < kJointCount; ++j) {
      capture.joints[t][j] = glm::mix(s0.joints[j], s1.joints[j], a);
    }
    TrackedTick& tick = capture.tracking[t];
    tick.t_s = time;
    tick.hmd = {glm::mix(s0.hmd_position, s1.hmd_position, a),
                glm::normalize(glm::slerp(s0.hmd_rotation, s1.hmd_rotation, a))};
    tick.left = {glm::mix(s0.left_position, s1.left_position, a),
                 glm::normalize(glm::slerp(s0.left_rotation, s1.left_rotation, a))};
    tick.right = {glm::mix(s0.right_position, s1.right_position, a),
                  glm::normalize(glm::slerp(s0.right_rotation, s1.right_rotation, a))};
  }

  // Height calibration as a headset would do it, from the first second: the median eye height of
  // the ticks within 5 cm of that second's highest (a clip may start bending down).
  std::vector<double> eyes;
  double highest = -1e9;
  for (std::size_t t = 0; t < ticks && capture.tracking[t].t_s < 1.0; ++t) {
    highest = std::max(highest, capture.tracking[t].hmd.position.y);
  }
  for (std::size_t t = 0; t < ticks && capture.tracking[t].t_s < 1.0; ++t) {
    if (capture.tracking[t].hmd.position.y > highest - 0.05) {
      eyes.push_back(capture.tracking[t].hmd.position.y);
    }
  }
  capture.eye_height_m = percentile(eyes, 0.5);
  return capture;
}

}  // namespace embody::mocap
