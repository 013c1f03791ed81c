// Writes small BVH files for the mocap and eval tests: an MB-named (CMU MotionBuilder) skeleton in
// CMU units.
#pragma once

#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace embody::mocap::testing {

inline constexpr double kCmuUnitM = 0.0254 / 0.45;

struct TinyJoint {
  const char* name;
  int parent;
  double x, y, z;     // offset in metres
  const char* order;  // rotation channel order, e.g. "ZXY"
  bool end_site = false;
};

// Rest pose = T-pose (arms along ±X), the character faces +Z, feet on y = 0.02 m (toe joints).
inline const std::vector<TinyJoint>& mb_joints() {
  static const std::vector<TinyJoint> joints = {
      {"Hips", -1, 0, 1.0, 0, "ZYX"},               // 0
      {"LHipJoint", 0, 0, 0, 0, "ZYX"},             // 1
      {"LeftUpLeg", 1, 0.1, -0.08, 0, "ZYX"},       // 2
      {"LeftLeg", 2, 0, -0.42, 0, "ZYX"},           // 3
      {"LeftFoot", 3, 0, -0.42, 0, "ZYX"},          // 4
      {"LeftToeBase", 4, 0, -0.06, 0.12, "ZYX"},    // 5
      {"", 5, 0, 0, 0.05, "", true},                // 6
      {"RHipJoint", 0, 0, 0, 0, "ZYX"},             // 7
      {"RightUpLeg", 7, -0.1, -0.08, 0, "ZYX"},     // 8
      {"RightLeg", 8, 0, -0.42, 0, "ZYX"},          // 9
      {"RightFoot", 9, 0, -0.42, 0, "ZYX"},         // 10
      {"RightToeBase", 10, 0, -0.06, 0.12, "ZYX"},  // 11
      {"", 11, 0, 0, 0.05, "", true},               // 12
      {"LowerBack", 0, 0, 0, 0, "ZYX"},             // 13
      {"Spine", 13, 0, 0.2, 0, "ZYX"},              // 14
      {"Spine1", 14, 0, 0.2, 0, "ZYX"},             // 15
      {"Neck", 15, 0, 0.12, 0, "ZYX"},              // 16
      {"Neck1", 16, 0, 0.06, 0, "ZYX"},             // 17
      {"Head", 17, 0, 0.06, 0, "ZYX"},              // 18
      {"", 18, 0, 0.15, 0, "", true},               // 19
      {"LeftShoulder", 15, 0.02, 0.1, 0, "ZXY"},    // 20
      {"LeftArm", 20, 0.16, 0, 0, "ZXY"},           // 21
      {"LeftForeArm", 21, 0.28, 0, 0, "ZXY"},       // 22
      {"LeftHand", 22, 0.26, 0, 0, "ZXY"},          // 23
      {"", 23, 0.08, 0, 0, "", true},               // 24
      {"RightShoulder", 15, -0.02, 0.1, 0, "ZXY"},  // 25
      {"RightArm", 25, -0.16, 0, 0, "ZXY"},         // 26
      {"RightForeArm", 26, -0.28, 0, 0, "ZXY"},     // 27
      {"RightHand", 27, -0.26, 0, 0, "ZXY"},        // 28
      {"", 28, -0.08, 0, 0, "", true},              // 29
  };
  return joints;
}

// Per-frame values: root position (metres) and, per joint, rotation in degrees about z, y, x.
struct TinyFrame {
  double root_x = 0, root_y = 0, root_z = 0;
  std::vector<std::array<double, 3>> zyx_deg;  // indexed like mb_joints(); zeros if empty
};

inline std::string write_mb_bvh(const std::vector<TinyFrame>& frames, double frame_time_s,
                                double metres_per_unit = kCmuUnitM) {
  const auto& joints = mb_joints();
  std::ostringstream out;
  out.precision(9);
  out << "HIERARCHY\n";
  std::vector<int> depth(joints.size(), 0);
  std::function<void(int)> emit = [&](int j) {
    const TinyJoint& joint = joints[static_cast<std::size_t>(j)];
    const std::string indent(static_cast<std::size_t>(depth[static_cast<std::size_t>(j)]) * 2, ' ');
    if (joint.end_site) {
      out << indent << "End Site\n";
    } else {
      out << indent << (joint.parent < 0 ? "ROOT " : "JOINT ") << joint.name << "\n";
    }
    out << indent << "{\n";
    out << indent << "  OFFSET " << joint.x / metres_per_unit << ' ' << joint.y / metres_per_unit
        << ' ' << joint.z / metres_per_unit << "\n";
    if (!joint.end_site) {
      out << indent << "  CHANNELS "
          << (joint.parent < 0 ? "6 Xposition Yposition Zposition " : "3 ");
      for (const char* c = joint.order; *c; ++c) {
        out << *c << "rotation ";
      }
      out << "\n";
    }
    for (std::size_t k = 0; k < joints.size(); ++k) {
      if (joints[k].parent == j) {
        depth[k] = depth[static_cast<std::size_t>(j)] + 1;
        emit(static_cast<int>(k));
      }
    }
    out << indent << "}\n";
  };
  emit(0);
  out << "MOTION\nFrames: " << frames.size() << "\nFrame Time: " << frame_time_s << "\n";
  for (const TinyFrame& f : frames) {
    bool first = true;
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const TinyJoint& joint = joints[j];
      if (joint.end_site) {
        continue;
      }
      const std::array<double, 3> zyx =
          j < f.zyx_deg.size() ? f.zyx_deg[j] : std::array<double, 3>{};
      if (joint.parent < 0) {
        out << (f.root_x - joint.x) / metres_per_unit << ' '
            << (f.root_y - joint.y) / metres_per_unit << ' '
            << (f.root_z - joint.z) / metres_per_unit;
        first = false;
      }
      for (const char* c = joint.order; *c; ++c) {
        const double v = *c == 'Z' ? zyx[0] : *c == 'Y' ? zyx[1] : zyx[2];
        out << (first ? "" : " ") << v;
        first = false;
      }
    }
    out << "\n";
  }
  return out.str();
}

// A converter-style clip: frame 0 the rest T-pose, then `frames` frames of arms hanging down
// while the root walks forward (+Z) at speed_mps, at 120 fps.
inline std::string mb_clip_with_tpose(int frames, double speed_mps = 0.5) {
  std::vector<TinyFrame> out;
  TinyFrame tpose;
  tpose.root_y = 1.0;
  out.push_back(tpose);
  for (int f = 0; f < frames; ++f) {
    TinyFrame frame;
    frame.root_x = 0.3;
    frame.root_y = 1.0;
    frame.root_z = 0.4 + speed_mps * f / 120.0;
    frame.zyx_deg.resize(mb_joints().size());
    frame.zyx_deg[21] = {-85.0, 0.0, 0.0};  // LeftArm down
    frame.zyx_deg[26] = {85.0, 0.0, 0.0};   // RightArm down
    out.push_back(frame);
  }
  return write_mb_bvh(out, 1.0 / 120.0);
}

}  // namespace embody::mocap::testing
