// Ground truth from a captured BVH clip: the joints Embody is compared on, and what a headset and
// two controllers would have reported, both in metres, world space (+Y up, floor at y = 0),
// resampled to the solver's tick rate.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "embody/mocap/bvh.h"

namespace embody::mocap {

// The three CMU conversions in common use (data/mocap/README.md).
enum class NamingScheme { kMb, kMax, kCc3 };
std::string_view to_string(NamingScheme scheme);

// The joints compared between the captured and the solved body (docs/accuracy.md, "Joints").
enum CompareJoint : int {
  kPelvis,  // midpoint of the two hip joints (thigh roots), on both bodies
  kLeftHip,
  kRightHip,
  kLeftKnee,
  kRightKnee,
  kLeftAnkle,
  kRightAnkle,
  kLeftToe,
  kRightToe,
  kSpine,  // 1/3 of the way along the trunk polyline, pelvis -> neck, by arc length
  kChest,  // 2/3 of the way along the same polyline
  kNeck,   // base of the neck
  kHead,   // head joint (top of the neck)
  kLeftShoulder,
  kRightShoulder,
  kLeftElbow,
  kRightElbow,
  kLeftWrist,
  kRightWrist,
  kCompareJointCount
};
inline constexpr std::size_t kJointCount = static_cast<std::size_t>(kCompareJointCount);
extern const std::array<std::string_view, kJointCount> kCompareJointNames;
bool is_upper_body(std::size_t joint);  // spine, chest, neck, head, shoulders, elbows, wrists
bool is_lower_body(std::size_t joint);  // pelvis, hips, knees, ankles, toes
bool is_foot(std::size_t joint);        // ankles, toes

using JointPositions = std::array<glm::dvec3, kJointCount>;

// Arc-length point at `fraction` (0..1) of a polyline; the first point if it has zero length.
glm::dvec3 point_along(const std::vector<glm::dvec3>& polyline, double fraction);

// Pose of a tracked device in world space; OpenXR axes: identity looks down -Z with +Y up.
struct DevicePose {
  glm::dvec3 position{0.0};
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
};

// The p-quantile (0..1) of `values`, interpolating between neighbours; 0 for none.
double percentile(std::vector<double> values, double p);

// Where a controller's grip is for a wrist pose: `grip_to_wrist_m` behind the wrist along the
// controller's -Z, since a solver puts the wrist that far along +Z from the grip
// (SolverParams::grip_to_wrist_m, 0.07 m by default).
DevicePose controller_from_wrist(const DevicePose& wrist, double grip_to_wrist_m);

struct TrackedTick {
  double t_s = 0.0;
  DevicePose hmd;    // eyes: between the eyes, looking where the head looks
  DevicePose left;   // left wrist; -Z along the forearm (elbow -> wrist) at the first frame
  DevicePose right;  // right wrist, likewise
};

// What load_capture found out about a clip.
struct CaptureInfo {
  NamingScheme scheme = NamingScheme::kMb;
  std::string unit;  // "m", "cm" or "CMU units"
  double metres_per_unit = 1.0;
  double stature_m = 0.0;      // head top (or head joint) to lowest foot joint, tallest frame
  bool dropped_tpose = false;  // frame 0 was a converter's T-pose / bind pose and was dropped
  double floor_y_m = 0.0;      // the estimated floor in the file's coordinates, in metres
  double source_fps = 0.0;
  std::size_t source_frames = 0;  // after dropping the T-pose
};

struct Capture {
  std::string name;
  CaptureInfo info;
  double tick_hz = 60.0;
  std::vector<JointPositions> joints;  // per tick, metres, floor at y = 0
  std::vector<TrackedTick> tracking;   // per tick
  double eye_height_m = 0.0;           // median HMD height over the first second (calibration)
};

// Options of the derivation; the defaults are what embody-eval uses (the demo bots and
// embody-replay set tick_hz to their own rate).
struct CaptureOptions {
  double tick_hz = 60.0;
  // Eyes relative to the head joint, in the HMD frame (x right, y up, -z forward), for skeletons
  // without eye joints (MB, MAX): the mean offset of the CC3 skeleton's eyes over its eight clips
  // (2.5 cm up, 11 cm forward).
  glm::dvec3 eye_offset_hmd_m{0.0, 0.025, -0.11};
};

// Detects the naming scheme, the unit and a leading T-pose, estimates the floor and derives the
// ground truth. Throws BvhError naming the clip when a needed joint is missing or the height is
// not a human's in any known unit.
Capture load_capture(BvhClip clip, const std::string& name, const CaptureOptions& options = {});

NamingScheme detect_scheme(const BvhClip& clip, const std::string& name);
// True when frame 0 is a converter's pose (a T-pose or another bind pose) that frame 1 abruptly
// leaves: the root-relative shape changes 4x more from frame 0 to 1 than between frames 1..5.
bool has_leading_tpose(const BvhClip& clip, NamingScheme scheme);

}  // namespace embody::mocap
