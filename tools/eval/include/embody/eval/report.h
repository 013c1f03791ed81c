// Output of embody-eval: the text table, the JSON document and the per-tick CSV dump.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "embody/eval/metrics.h"
#include "embody/eval/mocap.h"

namespace embody::eval {

struct ClipResult {
  std::string name;
  CaptureInfo info;
  double eye_height_m = 0.0;
  ClipMetrics metrics;
  std::vector<JointPositions> captured;  // per tick
  std::vector<JointPositions> solved;    // per tick
  std::vector<TrackedTick> tracking;     // per tick: what the solver was given (HMD, wrists)
};

// One row per clip, then the mean over clips; the legend follows the table.
void print_table(std::ostream& out, const std::vector<ClipResult>& results, const std::string& mode,
                 double tick_hz);

nlohmann::json metrics_json(const ClipMetrics& m);
nlohmann::json results_json(const std::vector<ClipResult>& results, const std::string& mode,
                            double tick_hz);

// CSV header: clip,tick,t_s,<for each compared joint: cap_<joint>_x,_y,_z>,<sol_<joint>_x,_y,_z>
void write_dump(std::ostream& out, const std::vector<ClipResult>& results, double tick_hz);

}  // namespace embody::eval
