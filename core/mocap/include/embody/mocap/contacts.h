// Foot contact of a captured body: which foot is on the ground at each tick. One definition,
// shared by the evaluation (steps, cadence, skating) and the motion database (which frames have a
// foot down), so the gait drawn from the database and the figures that judge it agree on it.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "embody/mocap/capture.h"

namespace embody::mocap {

struct ContactOptions {
  // A foot is in contact when its toe or ankle joint is within height_m of the local ground level
  // of that joint (the lower of the left and right joint within +-ground_window_s) and moves
  // horizontally slower than speed_mps; runs shorter than min_run_s are merged into their
  // neighbours.
  double height_m = 0.05;
  double ground_window_s = 1.0;
  double speed_mps = 0.30;
  double min_run_s = 0.05;
};

using FootContacts = std::array<std::vector<bool>, 2>;  // [0] left, [1] right, per tick

FootContacts detect_contacts(const std::vector<JointPositions>& body, double tick_hz,
                             const ContactOptions& options = {});

// Horizontal speed (m/s) of `joint` at tick t: the central difference over ticks t-1..t+1.
double horizontal_speed(const std::vector<JointPositions>& body, std::size_t t, std::size_t joint,
                        double tick_hz);

// Flips bounded runs of `value` shorter than min_run ticks to !value.
void remove_short_runs(std::vector<bool>& v, std::size_t min_run, bool value);

}  // namespace embody::mocap
