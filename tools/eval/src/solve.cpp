#include "embody/eval/solve.h"

#include <charconv>
#include <cstdlib>
#include <stdexcept>
#include <string>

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

// The solver puts the wrist at grip + R * (0, 0, grip_to_wrist_m); the captured wrist is where
// the wrist must end up, so the controller is placed that far before it.
core::Pose controller_pose(const DevicePose& wrist, float grip_to_wrist_m) {
  core::Pose pose;
  pose.orientation_ws = to_float(wrist.rotation);
  pose.position_ws =
      to_float(wrist.position) - pose.orientation_ws * glm::vec3(0.f, 0.f, grip_to_wrist_m);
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
  return mode == SolverMode::kSeed ? core::SolverParams::seed() : core::SolverParams::embody();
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

std::vector<JointPositions> solve_capture(const Capture& capture,
                                          const core::SolverParams& params) {
  if (capture.tracking.empty()) {
    return {};
  }
  // Calibration: the first tick's poses with the HMD at the eye height calibrated from the first
  // second (Capture::eye_height_m). CMU records no sex or mass: de Leva's average male.
  core::TrackingInput standing = input_at(capture.tracking.front(), params.grip_to_wrist_m);
  standing.hmd.position_ws.y = static_cast<float>(capture.eye_height_m);
  core::BodySolver solver;
  const core::CalibrationError calibration =
      solver.calibrate(core::BodyProfile::average_male(), params, standing);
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
