#include "embody/eval/solve.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "embody/core/body_solver.h"

namespace embody::eval {
namespace {

namespace core = embody::core;

glm::vec3 to_float(const glm::dvec3& v) {
  return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
}

glm::quat to_float(const glm::dquat& q) {
  return glm::normalize(glm::quat(static_cast<float>(q.w), static_cast<float>(q.x),
                                  static_cast<float>(q.y), static_cast<float>(q.z)));
}

// The captured wrist is where the solved wrist must end up, so the controller is placed at the
// grip behind it.
core::Pose controller_pose(const DevicePose& wrist, float grip_to_wrist_m) {
  const DevicePose grip = controller_from_wrist(wrist, grip_to_wrist_m);
  core::Pose pose;
  pose.orientation_ws = to_float(grip.rotation);
  pose.position_ws = to_float(grip.position);
  return pose;
}

core::TrackingInput input_at(const TrackedTick& tick, float grip_to_wrist_m) {
  core::TrackingInput input;
  input.time_s = tick.t_s;
  input.hmd.position_ws = to_float(tick.hmd.position);
  input.hmd.orientation_ws = to_float(tick.hmd.rotation);
  input.left_controller = controller_pose(tick.left, grip_to_wrist_m);
  input.right_controller = controller_pose(tick.right, grip_to_wrist_m);
  input.valid_mask = core::kAllValid;
  return input;
}

}  // namespace

MeasuredBody measure_body(const Capture& capture, float eye_height_ratio) {
  if (capture.joints.empty() || capture.joints.size() != capture.tracking.size()) {
    throw std::invalid_argument(capture.name + ": no ticks to measure a body from");
  }
  // Bone lengths do not change over a clip (BVH offsets are fixed), but the compared joints are
  // resampled, so medians over the ticks stand in for them.
  const auto length = [&](CompareJoint a, CompareJoint b) {
    std::vector<double> v;
    v.reserve(capture.joints.size());
    for (const JointPositions& p : capture.joints) {
      v.push_back(glm::length(p[a] - p[b]));
    }
    return percentile(std::move(v), 0.5);
  };
  const auto mean2 = [&](CompareJoint l1, CompareJoint l2, CompareJoint r1, CompareJoint r2) {
    return 0.5 * (length(l1, l2) + length(r1, r2));
  };
  const double thigh = mean2(kLeftHip, kLeftKnee, kRightHip, kRightKnee);
  const double shank = mean2(kLeftKnee, kLeftAnkle, kRightKnee, kRightAnkle);
  const double foot = mean2(kLeftAnkle, kLeftToe, kRightAnkle, kRightToe);
  const double upper_arm = mean2(kLeftShoulder, kLeftElbow, kRightShoulder, kRightElbow);
  const double forearm = mean2(kLeftElbow, kLeftWrist, kRightElbow, kRightWrist);
  const double hip_separation = length(kLeftHip, kRightHip);
  const double shoulder_separation = length(kLeftShoulder, kRightShoulder);
  // The trunk as long as it gets (a spine bent over a ball is shorter pelvis to neck than an
  // upright one): the 95th percentile over the clip.
  std::vector<double> trunk_lengths;
  for (const JointPositions& p : capture.joints) {
    trunk_lengths.push_back(glm::length(p[kNeck] - p[kPelvis]));
  }
  const double trunk = percentile(std::move(trunk_lengths), 0.95);
  const double neck_to_head = length(kNeck, kHead);
  // Along the trunk (pelvis -> neck): how far the shoulder joints sit below the neck, from the
  // quarter of the ticks with the most upright trunk (bent over a ball, the shoulders roll forward
  // and up the trunk's axis); never above the neck. The ankle's height over a flat foot: a low
  // percentile of the ankles' height (the lowest ticks are the planted ones).
  std::vector<std::pair<double, double>> upright_and_drop;
  std::vector<double> eye_up, eye_forward, ankle_heights;
  for (std::size_t t = 0; t < capture.joints.size(); ++t) {
    const JointPositions& p = capture.joints[t];
    const glm::dvec3 axis = glm::normalize(p[kNeck] - p[kPelvis]);
    upright_and_drop.emplace_back(
        -axis.y, glm::dot(p[kNeck] - 0.5 * (p[kLeftShoulder] + p[kRightShoulder]), axis));
    const TrackedTick& tick = capture.tracking[t];
    // The eyes above the head joint along the neck's axis (neck -> head), and ahead of it: the
    // HMD's own frame is level at the clip's first frame, whatever the head's pitch was then.
    const glm::dvec3 skull_up = glm::normalize(p[kHead] - p[kNeck]);
    const glm::dvec3 eyes = tick.hmd.position - p[kHead];
    const double up = glm::dot(eyes, skull_up);
    eye_up.push_back(up);
    eye_forward.push_back(glm::length(eyes - up * skull_up));
    ankle_heights.push_back(std::min(p[kLeftAnkle].y, p[kRightAnkle].y));
  }
  std::sort(upright_and_drop.begin(), upright_and_drop.end());
  std::vector<double> shoulder_drop;
  for (std::size_t i = 0; i < std::max<std::size_t>(1, upright_and_drop.size() / 4); ++i) {
    shoulder_drop.push_back(upright_and_drop[i].second);
  }
  const double ankle = percentile(std::move(ankle_heights), 0.05);
  const double knee_height = ankle + shank;
  const double hip_height = knee_height + thigh;
  const double neck_height = hip_height + trunk;
  const double head_height = neck_height + neck_to_head;
  const double eye_height = head_height + percentile(eye_up, 0.5);
  const double stature = eye_height / eye_height_ratio;

  MeasuredBody body;
  body.eye_height_m = eye_height;
  body.stature_m = stature;
  core::HumanoidProportions& q = body.proportions;
  q.eye_height = eye_height_ratio;
  q.chin_height = static_cast<float>(head_height / stature);
  q.neck_height = static_cast<float>(neck_height / stature);
  q.shoulder_height =
      static_cast<float>((neck_height - std::max(percentile(shoulder_drop, 0.5), 0.0)) / stature);
  q.hip_height = static_cast<float>(hip_height / stature);
  q.knee_height = static_cast<float>(knee_height / stature);
  q.ankle_height = static_cast<float>(ankle / stature);
  q.shoulder_width = static_cast<float>(shoulder_separation / stature);
  q.hip_width = static_cast<float>(2.0 * hip_separation / stature);
  q.upper_arm_length = static_cast<float>(upper_arm / stature);
  q.forearm_length = static_cast<float>(forearm / stature);
  // The rest foot runs 0.7 ankle heights down and 0.55 foot lengths forward (skeleton.cpp).
  const double drop = 0.7 * ankle;
  q.foot_length =
      static_cast<float>(std::sqrt(std::max(foot * foot - drop * drop, 0.0)) / 0.55 / stature);
  q.eye_forward = static_cast<float>(percentile(eye_forward, 0.5) / stature);
  return body;
}

JointPositions compared_from_solver(const glm::dvec3* j) {
  using core::Joint;
  const auto at = [&](Joint joint) { return j[core::index_of(joint)]; };
  JointPositions p;
  p[kLeftHip] = at(Joint::left_upper_leg);
  p[kRightHip] = at(Joint::right_upper_leg);
  p[kPelvis] = 0.5 * (p[kLeftHip] + p[kRightHip]);
  p[kLeftKnee] = at(Joint::left_lower_leg);
  p[kRightKnee] = at(Joint::right_lower_leg);
  p[kLeftAnkle] = at(Joint::left_foot);
  p[kRightAnkle] = at(Joint::right_foot);
  p[kLeftToe] = at(Joint::left_toes);
  p[kRightToe] = at(Joint::right_toes);
  p[kNeck] = at(Joint::neck);
  p[kHead] = at(Joint::head);
  p[kLeftShoulder] = at(Joint::left_upper_arm);
  p[kRightShoulder] = at(Joint::right_upper_arm);
  p[kLeftElbow] = at(Joint::left_lower_arm);
  p[kRightElbow] = at(Joint::right_lower_arm);
  p[kLeftWrist] = at(Joint::left_hand);
  p[kRightWrist] = at(Joint::right_hand);
  // The same trunk polyline as on the captured body: pelvis, root, spine chain, neck.
  const std::vector<glm::dvec3> trunk = {p[kPelvis],       at(Joint::hips),        at(Joint::spine),
                                         at(Joint::chest), at(Joint::upper_chest), p[kNeck]};
  p[kSpine] = point_along(trunk, 1.0 / 3.0);
  p[kChest] = point_along(trunk, 2.0 / 3.0);
  return p;
}

core::SolverParams params_for(SolverMode mode) {
  switch (mode) {
    case SolverMode::kSeed:
      return core::SolverParams::seed();
    case SolverMode::kMatch:
      return core::SolverParams::match();
    case SolverMode::kEmbody:
      break;
  }
  return core::SolverParams::embody();
}

void apply_params_json(std::string_view json_text, core::SolverParams& params) {
  const nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) {
    throw std::runtime_error("solver parameters must be a JSON object of field: value");
  }
  core::SolverParams result = params;
  for (const auto& [name, value] : doc.items()) {
    bool known = false;
    for (const core::SolverParamFloat& f : core::solver_param_floats()) {
      if (f.name == name) {
        if (!value.is_number()) {
          throw std::runtime_error("solver parameter '" + name + "' takes a number");
        }
        result.*f.field = value.get<float>();
        known = true;
      }
    }
    for (const core::SolverParamBool& f : core::solver_param_bools()) {
      if (f.name == name) {
        if (!value.is_boolean()) {
          throw std::runtime_error("solver parameter '" + name + "' takes true or false");
        }
        result.*f.field = value.get<bool>();
        known = true;
      }
    }
    if (!known) {
      throw std::runtime_error("unknown solver parameter '" + name +
                               "' (the names are SolverParams' fields, core/include/embody/core/"
                               "solver_params.h)");
    }
  }
  if (const core::ParamsError e = core::validate(result); e != core::ParamsError::ok) {
    throw std::runtime_error("the solver parameters are invalid: " +
                             std::string(core::to_string(e)));
  }
  params = result;
}

std::string params_json(const core::SolverParams& params) {
  nlohmann::ordered_json doc = nlohmann::ordered_json::object();
  for (const core::SolverParamFloat& f : core::solver_param_floats()) {
    // The float's shortest decimal form (0.936, not 0.9359999895), read back as a double.
    char text[32];
    const auto end = std::to_chars(text, text + sizeof text, params.*f.field).ptr;
    doc[std::string(f.name)] = std::strtod(std::string(text, end).c_str(), nullptr);
  }
  for (const core::SolverParamBool& f : core::solver_param_bools()) {
    doc[std::string(f.name)] = params.*f.field;
  }
  return doc.dump(2);
}

std::vector<JointPositions> solve_capture(const Capture& capture, SolverMode mode) {
  return solve_capture(capture, params_for(mode));
}

std::vector<JointPositions> solve_capture(const Capture& capture, const core::SolverParams& params,
                                          BodyModel body_model,
                                          const core::MotionDatabase* database) {
  if (capture.tracking.empty()) {
    return {};
  }
  // Calibration: the first tick's poses with the HMD at the eye height calibrated from the first
  // second (Capture::eye_height_m). CMU records no sex or mass: de Leva's average male.
  core::TrackingInput standing = input_at(capture.tracking.front(), params.grip_to_wrist_m);
  standing.hmd.position_ws.y = static_cast<float>(capture.eye_height_m);
  core::BodySolver solver;
  solver.set_motion_database(database);
  core::CalibrationError calibration;
  if (body_model == BodyModel::kMeasured) {
    const MeasuredBody body = measure_body(capture, params.eye_height_ratio);
    standing.hmd.position_ws.y = static_cast<float>(body.eye_height_m);
    calibration =
        solver.calibrate(core::BodyProfile::average_male(), params, standing, body.proportions);
  } else {
    calibration = solver.calibrate(core::BodyProfile::average_male(), params, standing);
  }
  if (calibration != core::CalibrationError::ok) {
    throw std::runtime_error(capture.name + ": the solver refused calibration (" +
                             std::string(core::to_string(calibration)) + ", eye height " +
                             std::to_string(capture.eye_height_m) + " m)");
  }
  const auto dt_s = static_cast<float>(1.0 / capture.tick_hz);
  std::vector<JointPositions> solved;
  solved.reserve(capture.tracking.size());
  core::SolveOutput out;
  glm::dvec3 joints[core::kJointCount];
  for (const TrackedTick& tick : capture.tracking) {
    const core::InputError error = solver.step(dt_s, input_at(tick, params.grip_to_wrist_m), out);
    if (error != core::InputError::ok) {
      throw std::runtime_error(
          capture.name + ": the solver rejected the input at t = " + std::to_string(tick.t_s) +
          " s (" + std::string(core::to_string(error)) + ")");
    }
    for (int j = 0; j < core::kJointCount; ++j) {
      joints[j] = glm::dvec3(out.world[static_cast<std::size_t>(j)].position);
    }
    solved.push_back(compared_from_solver(joints));
  }
  return solved;
}

}  // namespace embody::eval
