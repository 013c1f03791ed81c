// The match gait's database from captured clips (docs/motion-matching.md, "Database"): per tick of
// each capture, the features a headset would have shown (core's MatchFeatureHistory, the code the
// solver runs) and the captured lower body in the HMD's heading space, in eye heights.
//
// Tools-side: it reads captures through this folder's mocap reader. Product code builds from
// already-loaded captures the same way or loads a built database; it never includes tools/.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "embody/core/motion_database.h"
#include "embody/eval/mocap.h"

namespace embody::eval {

// The subject of a clip from its file name: the three digits after "cc_" (cc_007_06_walk -> 007),
// or after "cmu" (cmu131_01_start_walk_stop_m -> 131); "" when neither.
std::string subject_of(std::string_view path);

// Appends one capture's ticks as a clip. The capture's floor is y = 0 and its standing eye height
// (Capture::eye_height_m, the solver's calibration height) is the unit of length.
void add_capture(const Capture& capture, core::MotionDatabaseBuilder& builder, int group = -1);

// Feature group weights from a JSON object by MatchFeatureWeights' field names, e.g.
// {"feet": 0.5}; the others keep their defaults. Throws std::runtime_error naming a bad field.
core::MatchFeatureWeights match_weights_json(std::string_view json_text);

// Reads every clip (BVH files, or folders of them) whose subject is not in `exclude_subjects`,
// at `tick_hz`, and builds the database. `used` gets the clips it took. Throws BvhError for a
// clip it cannot read.
core::MotionDatabaseStorage build_match_database(const std::vector<std::string>& paths,
                                                 const std::vector<std::string>& exclude_subjects,
                                                 double tick_hz,
                                                 const core::MatchFeatureWeights& weights,
                                                 std::vector<std::string>* used = nullptr);

}  // namespace embody::eval
