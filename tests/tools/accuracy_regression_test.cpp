// Accuracy regression on real motion capture: the solver must not get worse than it was when
// these bounds were set (docs/accuracy.md, "Regression test").
//
// AccuracyHeldOut scores the one subject no preset was fitted to (CMU subject 005, 20 clips of
// data/mocap/manifest.csv) in every mode, statue included: a change that makes unseen motion worse
// fails here. Each bound is the fold's measured mean plus 5 % and a small absolute slack.
// AccuracyInSample keeps a few of the ten clips the embody preset was fitted to, at measured + 15
// %.
#include <cctype>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "embody/eval/metrics.h"
#include "embody/eval/solve.h"
#include "embody/eval/statue.h"
#include "embody/mocap/capture.h"

namespace embody::eval {
namespace {

enum class Mode { kStatue, kSeed, kEmbody };

std::string mode_name(Mode mode) {
  switch (mode) {
    case Mode::kStatue:
      return "statue";
    case Mode::kSeed:
      return "seed";
    case Mode::kEmbody:
      return "embody";
  }
  return "?";
}

std::vector<JointPositions> solve(const Capture& capture, Mode mode) {
  if (mode == Mode::kStatue) {
    return statue_capture(capture);
  }
  return solve_capture(capture, mode == Mode::kSeed ? SolverMode::kSeed : SolverMode::kEmbody);
}

// The manifest's clips of one subject, as paths (the first two columns are file and subject).
std::vector<std::string> clips_of_subject(const std::string& subject) {
  const std::string dir = EMBODY_MOCAP_DIR;
  std::ifstream in(dir + "/manifest.csv");
  std::vector<std::string> paths;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    const std::size_t a = line.find(',');
    const std::size_t b = line.find(',', a + 1);
    if (a != std::string::npos && b != std::string::npos &&
        line.substr(a + 1, b - a - 1) == subject) {
      paths.push_back(dir + "/" + line.substr(0, a));
    }
  }
  return paths;
}

struct FoldBound {
  Mode mode;
  // The fold's means when the bounds were set: MPJPE lower and all (cm), foot slide of the solved
  // feet and skating at captured contact (cm/s), cadence error (steps/min), jitter (m/s^3).
  double lower_cm, all_cm, slide_cm_s, skate_cm_s, cadence_error_spm, jitter_m_s3;
};

class AccuracyHeldOut : public ::testing::TestWithParam<FoldBound> {};

TEST_P(AccuracyHeldOut, Subject005StaysWithinTheMeasuredBounds) {
  const FoldBound& b = GetParam();
  const std::vector<std::string> clips = clips_of_subject("005");
  ASSERT_EQ(clips.size(), 20u);
  std::vector<ClipMetrics> per_clip;
  for (const std::string& path : clips) {
    const Capture capture = load_capture(read_bvh_file(path), path);
    per_clip.push_back(compute_metrics(capture.joints, solve(capture, b.mode), capture.tick_hz));
  }
  const ClipMetrics m = mean_metrics(per_clip);
  const auto bound = [](double measured, double slack) { return 1.05 * measured + slack; };
  const std::string mode = mode_name(b.mode);
  EXPECT_LE(m.mpjpe_lower_cm, bound(b.lower_cm, 0.2)) << mode;
  EXPECT_LE(m.mpjpe_all_cm, bound(b.all_cm, 0.2)) << mode;
  EXPECT_LE(m.foot_slide_solved_cm_s, bound(b.slide_cm_s, 1.0)) << mode;
  EXPECT_LE(m.skate_at_captured_contact_cm_s, bound(b.skate_cm_s, 1.0)) << mode;
  EXPECT_LE(m.cadence_error_spm, bound(b.cadence_error_spm, 2.0)) << mode;
  EXPECT_LE(m.jitter_solved_m_s3, bound(b.jitter_m_s3, 20.0)) << mode;
  std::printf(
      "subject 005 %s: lower %.2f all %.2f slide %.2f skate %.2f cadence error %.2f "
      "jitter %.1f\n",
      mode.c_str(), m.mpjpe_lower_cm, m.mpjpe_all_cm, m.foot_slide_solved_cm_s,
      m.skate_at_captured_contact_cm_s, m.cadence_error_spm, m.jitter_solved_m_s3);
}

std::string fold_name(const ::testing::TestParamInfo<FoldBound>& param_info) {
  return mode_name(param_info.param.mode);
}

INSTANTIATE_TEST_SUITE_P(
    Mocap, AccuracyHeldOut,
    ::testing::Values(FoldBound{Mode::kStatue, 28.38, 23.17, 55.68, 65.00, 32.15, 2113.0},
                      FoldBound{Mode::kSeed, 30.48, 20.19, 16.57, 44.47, 72.19, 2344.1},
                      FoldBound{Mode::kEmbody, 31.81, 19.06, 52.04, 49.09, 16.51, 1471.7}),
    fold_name);

struct Bound {
  const char* clip;
  SolverMode mode;
  // Measured values (cm, cm, cm/s, m/s^3) when the bounds were set.
  double mpjpe_all_cm, mpjpe_lower_cm, skate_cm_s, jitter_m_s3;
};

std::string mode_name(SolverMode mode) {
  return mode == SolverMode::kSeed ? "seed" : "embody";
}

class AccuracyInSample : public ::testing::TestWithParam<Bound> {};

TEST_P(AccuracyInSample, StaysWithinTheMeasuredBounds) {
  const Bound& b = GetParam();
  const std::string path = std::string(EMBODY_MOCAP_DIR) + "/" + b.clip + ".bvh";
  const Capture capture = load_capture(read_bvh_file(path), b.clip);
  const ClipMetrics m =
      compute_metrics(capture.joints, solve_capture(capture, b.mode), capture.tick_hz);
  const auto bound = [](double measured, double slack) { return 1.15 * measured + slack; };
  EXPECT_LE(m.mpjpe_all_cm, bound(b.mpjpe_all_cm, 0.3)) << b.clip << " " << mode_name(b.mode);
  EXPECT_LE(m.mpjpe_lower_cm, bound(b.mpjpe_lower_cm, 0.3)) << b.clip << " " << mode_name(b.mode);
  EXPECT_LE(m.skate_at_captured_contact_cm_s, bound(b.skate_cm_s, 1.0))
      << b.clip << " " << mode_name(b.mode);
  EXPECT_LE(m.jitter_solved_m_s3, bound(b.jitter_m_s3, 20.0)) << b.clip << " " << mode_name(b.mode);
  std::printf("%s %s: all %.2f lower %.2f skate %.2f jitter %.1f\n", b.clip,
              mode_name(b.mode).c_str(), m.mpjpe_all_cm, m.mpjpe_lower_cm,
              m.skate_at_captured_contact_cm_s, m.jitter_solved_m_s3);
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
    Mocap, AccuracyInSample,
    ::testing::Values(
        Bound{"cc_006_01_walk", SolverMode::kSeed, 12.95, 18.88, 117.97, 3811.0},
        Bound{"cc_006_01_walk", SolverMode::kEmbody, 7.17, 10.47, 20.89, 1013.3},
        Bound{"cc_006_10_turn_in_place_left_excerpt", SolverMode::kSeed, 15.11, 19.98, 6.87,
              1105.3},
        Bound{"cc_006_10_turn_in_place_left_excerpt", SolverMode::kEmbody, 10.99, 17.07, 36.98,
              801.8},
        Bound{"cc_002_06_bend_scoop_pickup_excerpt", SolverMode::kSeed, 28.59, 41.95, 14.71,
              1864.6},
        Bound{"cc_002_06_bend_scoop_pickup_excerpt", SolverMode::kEmbody, 13.32, 19.57, 2.50,
              858.1},
        Bound{"cmu131_01_start_walk_stop_m", SolverMode::kSeed, 21.57, 33.32, 38.99, 1341.8},
        Bound{"cmu131_01_start_walk_stop_m", SolverMode::kEmbody, 13.00, 22.00, 28.85, 225.1},
        Bound{"cc_007_06_walk", SolverMode::kEmbody, 9.29, 15.25, 61.54, 1098.6}),
    name_of);

}  // namespace
}  // namespace embody::eval
