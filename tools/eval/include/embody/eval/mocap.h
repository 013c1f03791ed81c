// embody-eval measures captures read by embody_mocap (core/mocap): the clips, compared joints and
// tracked ticks are its vocabulary too, so embody::eval names them without a prefix.
#pragma once

#include "embody/mocap/bvh.h"
#include "embody/mocap/capture.h"

namespace embody::eval {
using namespace embody::mocap;
}  // namespace embody::eval
