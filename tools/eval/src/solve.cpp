#include "embody/eval/solve.h"

#include <stdexcept>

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

std::vector<JointPositions> solve_capture(const Capture& capture, SolverMode mode) {
  const core::SolverParams params =
      mode == SolverMode::kSeed ? core::SolverParams::seed() : core::SolverParams::embody();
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
