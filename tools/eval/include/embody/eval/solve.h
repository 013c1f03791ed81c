// Runs Embody's body solver (embody_core) over a capture: calibrate once, then one step per tick.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "embody/core/motion_database.h"
#include "embody/core/skeleton.h"
#include "embody/core/solver_params.h"
#include "embody/eval/mocap.h"

namespace embody::eval {

// SolverParams::seed() / embody() / match() (the match gait needs a database: solve_capture's).
enum class SolverMode { kSeed, kEmbody, kMatch };

// The solved compared joints per tick (capture.joints' layout). Throws std::runtime_error naming
// the clip when calibration fails or the solver rejects an input.
std::vector<JointPositions> solve_capture(const Capture& capture, SolverMode mode);
// Which body the solver is given. kCalibrated: the default humanoid scaled to the eye height of
// the clip's first second, as a headset calibrates (the default). kMeasured: the captured
// subject's own proportions and upright size (measure_body), as the learned methods' AMASS
// protocol gives the network each subject's body shape.
enum class BodyModel { kCalibrated, kMeasured };

// `database` is the match gait's (GaitMode::match); it must not hold the capture's subject for a
// held-out figure.
std::vector<JointPositions> solve_capture(const Capture& capture, const core::SolverParams& params,
                                          BodyModel body_model = BodyModel::kCalibrated,
                                          const core::MotionDatabase* database = nullptr);

// The captured subject's body in the solver's terms: bone lengths (medians over the clip), the
// ankles' height over a flat foot, the eyes' offset from the head joint, stacked upright into an
// eye height; proportions are fractions of stature = eye height / eye_height_ratio.
struct MeasuredBody {
  core::HumanoidProportions proportions;
  double eye_height_m = 0.0;
  double stature_m = 0.0;
};
// Throws std::invalid_argument for a capture without ticks.
MeasuredBody measure_body(const Capture& capture, float eye_height_ratio);

// The preset of a mode.
core::SolverParams params_for(SolverMode mode);

// Overrides `params` with the fields of a JSON object given by their SolverParams member names
// (numbers for float fields, true/false for switches), e.g. {"gait_swing_share": 0.75}. Throws
// std::runtime_error naming the field for an unknown name, a value of the wrong type, or a result
// that validate() refuses.
void apply_params_json(std::string_view json_text, core::SolverParams& params);

// Every float and bool field of `params` by name, as a JSON object text (apply_params_json's
// input format).
std::string params_json(const core::SolverParams& params);

// From the solver's 22 joints (world positions, the core's wire order) to the compared joints.
// `joints22` holds 22 positions.
JointPositions compared_from_solver(const glm::dvec3* joints22);

}  // namespace embody::eval
