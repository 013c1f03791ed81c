#include "embody/core/solver_params.h"

#include <limits>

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
  EXPECT_EQ(p.hip_hinge_max_m, 0.f);      // every [embody] switch off
  EXPECT_EQ(p.max_stance_width_m, 0.f);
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

}  // namespace
}  // namespace embody::core
