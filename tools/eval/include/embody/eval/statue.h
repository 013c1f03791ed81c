// The sliding statue: the naive avatar every solver must beat. It knows only the HMD: the captured
// body of the clip's first tick (its first real frame: a converter's T-pose is already dropped)
// is carried rigidly under the HMD, turning with its heading. It never steps and never bends, so
// its scores are the floor a body solver is measured against (docs/accuracy.md, "Modes").
#pragma once

#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "embody/eval/capture.h"

namespace embody::eval {

// The HMD's heading: the angle (rad) about +Y that turns -Z onto the horizontal part of the HMD's
// forward (-Z) axis; `previous` when the HMD looks (nearly) straight up or down.
double hmd_heading_rad(const glm::dquat& hmd_rotation, double previous);

// Per tick of `capture`, the statue's compared joints. Joint j at tick t is the first tick's joint
// j, offset from the first tick's HMD position, turned about +Y by the heading change since the
// first tick and added to the HMD's position at t. The lower-body joints (is_lower_body) keep
// their first-tick heights, so the statue's feet stay on the floor and slide; the upper body
// rides up and down with the HMD. Empty for a capture without ticks.
std::vector<JointPositions> statue_capture(const Capture& capture);

}  // namespace embody::eval
