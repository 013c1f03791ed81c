// Runs Embody's body solver (embody_core) over a capture: calibrate once, then one step per tick.
#pragma once

#include <string>
#include <vector>

#include "embody/eval/capture.h"

namespace embody::eval {

enum class SolverMode { kSeed, kEmbody };  // SolverParams::seed() / SolverParams::embody()

// The solved compared joints per tick (capture.joints' layout). Throws std::runtime_error naming
// the clip when calibration fails or the solver rejects an input.
std::vector<JointPositions> solve_capture(const Capture& capture, SolverMode mode);

// From the solver's 22 joints (world positions, the core's wire order) to the compared joints.
// `joints22` holds 22 positions.
JointPositions compared_from_solver(const glm::dvec3* joints22);

}  // namespace embody::eval
