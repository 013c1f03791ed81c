#include "embody/core/solver_params.h"

#include <algorithm>
#include <limits>
#include <string_view>
#include <vector>

#include <embody_test_matchers.h>

namespace embody::core {
namespace {

TEST(SolverParams, SeedIsThePaper) {
  const SolverParams p = SolverParams::seed();
  EXPECT_NEAR(p.theta_trigger_rad, 10.f * 3.14159265f / 180.f, 1e-6f);  // Algorithm 1
  EXPECT_EQ(p.check_distance_cop_m, 0.5f);                              // Algorithm 2
  EXPECT_EQ(p.check_distance_q_m, 0.3f);
  EXPECT_EQ(p.step_length_factor, 10.f);  // §2.4.1
  EXPECT_EQ(p.hmd_speed_factor, 10.f);
  EXPECT_EQ(p.max_step_duration_s, 1.f);  // §2.4
  EXPECT_EQ(p.reset_duration_s, 0.5f);    // Algorithm 5
  EXPECT_EQ(p.max_stance_width_m, 0.f);   // every [embody] switch off
  EXPECT_FALSE(p.foot_yaw_follows_body);
  EXPECT_EQ(validate(p), ParamsError::ok);
}

TEST(SolverParams, EmbodyPresetIsValidAndKeepsThePapersThresholds) {
  const SolverParams p = SolverParams::embody();
  EXPECT_EQ(validate(p), ParamsError::ok);
  EXPECT_EQ(p.check_distance_cop_m, 0.5f);
  EXPECT_GT(p.max_stance_width_m, 0.f);
}

TEST(SolverParams, RejectsNanNegativeAndZeroDuration) {
  SolverParams p = SolverParams::seed();
  p.trunk_damping = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(validate(p), ParamsError::non_finite);
  p = SolverParams::seed();
  p.check_distance_q_m = -0.3f;
  EXPECT_EQ(validate(p), ParamsError::negative);
  p = SolverParams::seed();
  p.max_step_duration_s = 0.f;
  EXPECT_EQ(validate(p), ParamsError::bad_step_duration);
  p = SolverParams::seed();
  p.eye_height_ratio = 1.2f;
  EXPECT_EQ(validate(p), ParamsError::bad_eye_ratio);
}

TEST(SolverParams, RejectsSharesAndSlackOutsideTheirRange) {
  SolverParams p = SolverParams::embody();
  p.gait_swing_share = 1.2f;  // a swing longer than a step would lift both feet
  EXPECT_EQ(validate(p), ParamsError::out_of_range);
  p = SolverParams::embody();
  p.gait_swing_share = 0.f;
  EXPECT_EQ(validate(p), ParamsError::out_of_range);
  p = SolverParams::embody();
  p.leg_slack_ratio = 0.2f;
  EXPECT_EQ(validate(p), ParamsError::out_of_range);
  p = SolverParams::embody();
  p.trunk_velocity_feedforward = 1.5f;  // more than the target's own velocity: it would overshoot
  EXPECT_EQ(validate(p), ParamsError::out_of_range);
  // Shares of one: a trunk bent past flat, a pole beyond the controller's guess, a vertical
  // feed-forward beyond the target's own.
  for (float SolverParams::*share :
       {&SolverParams::crouch_max_lean_share, &SolverParams::elbow_from_controller,
        &SolverParams::trunk_feedforward_vertical_share}) {
    p = SolverParams::embody();
    p.*share = 1.5f;
    EXPECT_EQ(validate(p), ParamsError::out_of_range);
  }
  EXPECT_EQ(to_string(ParamsError::out_of_range), "out_of_range");
}

TEST(SolverParams, FieldTablesNameEveryFieldOnceAndReachIt) {
  // Every listed field is a distinct member: setting each one to a marker changes that field
  // only, and a NaN in any of them is caught by validate() (which walks the same table).
  std::vector<std::string_view> names;
  for (const SolverParamFloat& f : solver_param_floats()) {
    names.push_back(f.name);
    SolverParams p = SolverParams::embody();
    p.*f.field = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(validate(p), ParamsError::non_finite) << f.name;
  }
  for (const SolverParamBool& f : solver_param_bools()) {
    names.push_back(f.name);
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(std::adjacent_find(names.begin(), names.end()), names.end());
  // sizeof: every float and bool member of SolverParams (plus the two one-byte enums) is listed.
  const std::size_t listed = solver_param_floats().size() * sizeof(float) +
                             solver_param_bools().size() * sizeof(bool) + sizeof(CalibrationMode) +
                             sizeof(GaitMode);
  EXPECT_LE(listed, sizeof(SolverParams));
  // Whatever is not listed is padding: at most 3 bytes after each bool or enum.
  EXPECT_GE(listed + 3 * (solver_param_bools().size() + 2), sizeof(SolverParams));
  EXPECT_NE(std::find(names.begin(), names.end(), "settle_on_first_tick"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "leg_slack_ratio"), names.end());
}

}  // namespace
}  // namespace embody::core
