// The match gait's database from captured clips (docs/motion-matching.md, "Database"): per tick of
// each capture, the features a headset would have shown (core's MatchFeatureHistory, the code the
// solver runs) and the captured lower body in the HMD's heading space, in eye heights.
//
// Start-up code of the product (the server builds its database with it) and of the tools (the
// evaluation builds one per held-out fold): it reads BVH through core/mocap and allocates.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "embody/core/motion_database.h"
#include "embody/mocap/capture.h"

namespace embody::motion_db {

// The subject of a clip from its file name: the three digits after "cc_" (cc_007_06_walk -> 007),
// or after "cmu" (cmu131_01_start_walk_stop_m -> 131); "" when neither.
std::string subject_of(std::string_view path);

// Appends one capture's ticks as a clip. The capture's floor is y = 0 and its standing eye height
// (Capture::eye_height_m, the solver's calibration height) is the unit of length. Clips of one
// `group` (a subject) are compared with the other groups' for the familiarity scale
// (motion_database.h); -1 puts the clip in a group of its own.
void add_capture(const mocap::Capture& capture, core::MotionDatabaseBuilder& builder,
                 int group = -1);

// Reads every clip (BVH files, or folders of them) whose subject is not in `exclude_subjects`,
// at `tick_hz`, and builds the database, one group per subject. `used` gets the clips it took.
// Throws mocap::BvhError for a clip it cannot read.
core::MotionDatabaseStorage build_motion_database(const std::vector<std::string>& paths,
                                                  const std::vector<std::string>& exclude_subjects,
                                                  double tick_hz,
                                                  const core::MatchFeatureWeights& weights = {},
                                                  std::vector<std::string>* used = nullptr);

}  // namespace embody::motion_db
