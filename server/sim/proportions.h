// The proportions a calibrate message carries (proto::Proportions, fractions of the avatar model's
// own stature) as the solver's HumanoidProportions (fractions of the stature it derives from the
// HMD: eye height / SolverParams::eye_height_ratio).
#pragma once

#include "embody/core/skeleton.h"
#include "embody/proto/messages.h"

namespace embody::server {

// Rescales `p` so that its eyes sit at `eye_height_ratio` of the stature: every height, width and
// length is multiplied by eye_height_ratio / p.eye_height (the trunk shares are ratios of lengths
// and stay). The solver takes the stature as eye height / eye_height_ratio, so without this a model
// whose eyes are at another fraction of its height would put its eyes off the HMD. The result is
// core::valid when `p` is proto::valid and eye_height_ratio is in (0, 1]. leg_slack stays 0 (the
// solver sets it from its parameters).
core::HumanoidProportions to_solver_proportions(const proto::Proportions& p,
                                                float eye_height_ratio);

}  // namespace embody::server
