// The evaluation's side of the match gait's database: it builds databases with core/motion_db
// (one per held-out fold) and reads feature weights from JSON (--db-weights).
#pragma once

#include <string_view>

#include "embody/core/motion_database.h"
#include "embody/motion_db/capture_database.h"

namespace embody::eval {

using motion_db::add_capture;
using motion_db::build_motion_database;
using motion_db::subject_of;

// Feature group weights from a JSON object by MatchFeatureWeights' field names, e.g.
// {"feet": 0.5}; the others keep their defaults. Throws std::runtime_error naming a bad field.
core::MatchFeatureWeights match_weights_json(std::string_view json_text);

}  // namespace embody::eval
