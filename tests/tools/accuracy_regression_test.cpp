// Accuracy regression on real motion capture: the solver must not get worse than it was when
// these bounds were set (docs/accuracy.md, "Regression test"). Each bound is the measured value
// plus 15 % (and a small absolute slack); improve the solver, then tighten the bounds.
#include <string>

#include <gtest/gtest.h>

#include "embody/eval/metrics.h"
#include "embody/eval/solve.h"
#include "embody/mocap/capture.h"

namespace embody::eval {
namespace {

struct Bound {
  const char* clip;
  SolverMode mode;
  // Measured values (cm, cm, cm/s, m/s^3) when the bounds were set.
  double mpjpe_all_cm, mpjpe_lower_cm, foot_skate_cm_s, jitter_m_s3;
};

std::string mode_name(SolverMode mode) {
  return mode == SolverMode::kSeed ? "seed" : "embody";
}

class AccuracyRegression : public ::testing::TestWithParam<Bound> {};

TEST_P(AccuracyRegression, StaysWithinTheMeasuredBounds) {
  const Bound& b = GetParam();
  const std::string path = std::string(EMBODY_MOCAP_DIR) + "/" + b.clip + ".bvh";
  const Capture capture = load_capture(read_bvh_file(path), b.clip);
  const ClipMetrics m =
      compute_metrics(capture.joints, solve_capture(capture, b.mode), capture.tick_hz);
  const auto bound = [](double measured, double slack) { return 1.15 * measured + slack; };
  EXPECT_LE(m.mpjpe_all_cm, bound(b.mpjpe_all_cm, 0.3)) << b.clip << " " << mode_name(b.mode);
  EXPECT_LE(m.mpjpe_lower_cm, bound(b.mpjpe_lower_cm, 0.3)) << b.clip << " " << mode_name(b.mode);
  EXPECT_LE(m.foot_skate_cm_s, bound(b.foot_skate_cm_s, 1.0)) << b.clip << " " << mode_name(b.mode);
  EXPECT_LE(m.jitter_solved_m_s3, bound(b.jitter_m_s3, 20.0)) << b.clip << " " << mode_name(b.mode);
  std::printf("%s %s: all %.2f lower %.2f skate %.2f jitter %.1f\n", b.clip,
              mode_name(b.mode).c_str(), m.mpjpe_all_cm, m.mpjpe_lower_cm, m.foot_skate_cm_s,
              m.jitter_solved_m_s3);
}

std::string name_of(const ::testing::TestParamInfo<Bound>& info) {
  std::string name = std::string(info.param.clip) + "_" + mode_name(info.param.mode);
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) {
      c = '_';
    }
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(
    Mocap, AccuracyRegression,
    ::testing::Values(
        Bound{"cc_006_01_walk", SolverMode::kSeed, 13.09, 18.99, 117.97, 3818.1},
        Bound{"cc_006_01_walk", SolverMode::kEmbody, 7.17, 10.47, 20.89, 1013.3},
        Bound{"cc_006_10_turn_in_place_left_excerpt", SolverMode::kSeed, 14.67, 19.82, 7.61,
              1135.7},
        Bound{"cc_006_10_turn_in_place_left_excerpt", SolverMode::kEmbody, 10.99, 17.07, 36.98,
              801.8},
        Bound{"cc_002_06_bend_scoop_pickup_excerpt", SolverMode::kSeed, 28.53, 42.14, 17.19,
              2052.5},
        Bound{"cc_002_06_bend_scoop_pickup_excerpt", SolverMode::kEmbody, 13.32, 19.57, 2.50,
              858.1},
        Bound{"cmu131_01_start_walk_stop_m", SolverMode::kSeed, 14.45, 22.85, 36.36, 1281.4},
        Bound{"cmu131_01_start_walk_stop_m", SolverMode::kEmbody, 13.00, 22.00, 28.85, 225.1},
        // The hand-swing gait phase's clearest case (lower body 20.0 cm before it).
        Bound{"cc_007_06_walk", SolverMode::kEmbody, 9.29, 15.25, 61.54, 1098.6}),
    name_of);

}  // namespace
}  // namespace embody::eval
