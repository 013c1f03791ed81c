#include "embody/core/body_profile.h"

#include <embody_test_matchers.h>

#include "core_test_util.h"

namespace embody::core {
namespace {

TEST(BodyProfile, DefaultsAreDeLevasReferenceSubjects) {
  const BodyProfile male;
  EXPECT_EQ(male.sex, Sex::male);
  EXPECT_FLOAT_EQ(male.mass_kg, 73.f);
  EXPECT_FLOAT_EQ(BodyProfile::average_female().mass_kg, 61.9f);
  EXPECT_EQ(validate(male), ProfileError::ok);
}

TEST(BodyProfile, SegmentMassesAreTable1TimesBodyMass) {
  const BodyProfile p{Sex::male, 80.f, 1.8f};
  EXPECT_NEAR(segment_mass_kg(p, Segment::head), 0.0694f * 80.f, 1e-5f);
  EXPECT_NEAR(segment_mass_kg(p, Segment::thigh), 0.1416f * 80.f, 1e-5f);
}

// The paper's Table 1 misprints de Leva's (1996) Table 4 twice: the upper trunk (15.95 % male,
// 15.54 % female) and the female trunk (45.57 %). De Leva's own values: upper trunk 15.96 % and
// 15.45 %, trunk 43.46 % and 42.57 %, each the sum of its three parts.
TEST(BodyProfile, TheTrunkMassesAreDeLevasNotThePapersMisprints) {
  const auto trunk = [](Sex sex) {
    const auto& t = segment_parameters(sex);
    return t[int(Segment::upper_trunk)].mass_fraction +
           t[int(Segment::middle_trunk)].mass_fraction + t[int(Segment::lower_trunk)].mass_fraction;
  };
  EXPECT_EQ(segment_parameters(Sex::male)[int(Segment::upper_trunk)].mass_fraction, 0.1596f);
  EXPECT_EQ(segment_parameters(Sex::female)[int(Segment::upper_trunk)].mass_fraction, 0.1545f);
  EXPECT_NEAR(trunk(Sex::male), 0.4346f, 1e-6f);
  EXPECT_NEAR(trunk(Sex::female), 0.4257f, 1e-6f);
}

TEST(BodyProfile, AllSixteenSegmentsWeighTheWholeBody) {
  // De Leva's tables sum to 100.00 % (male) and 99.99 % (female, his rounding to 0.01 %); with
  // the paper's misprints they summed to 99.99 % and 100.08 %.
  EXPECT_NEAR(total_segment_mass_kg(BodyProfile{Sex::male, 100.f, 1.7f}), 100.f, 1e-3f);
  EXPECT_NEAR(total_segment_mass_kg(BodyProfile{Sex::female, 100.f, 1.7f}), 99.99f, 1e-3f);
}

TEST(BodyProfile, RejectsImpossibleBodies) {
  EXPECT_EQ(validate(BodyProfile{Sex::male, 5.f, 1.7f}), ProfileError::bad_mass);
  EXPECT_EQ(validate(BodyProfile{Sex::male, 70.f, 3.5f}), ProfileError::bad_height);
}

// COM of the solved T-pose versus a sum done by hand from the rest skeleton and de Leva's table.
TEST(CenterOfMass, MatchesAHandComputedValueForTheTPose) {
  BodySolver solver;
  const BodyProfile profile{Sex::male, 80.f, 1.741f};
  TrackingInput in = test::standing_input();
  // Controllers exactly at the T-pose wrists (the wrist is 7 cm behind the grip, along +Z).
  ASSERT_EQ(solver.calibrate(profile, SolverParams::seed(), in), CalibrationError::ok);
  const float h = solver.stature_m();
  const float shoulder_y = 0.818f * h;
  const float half_shoulders = 0.5f * 0.259f * h;
  const float arm = (0.186f + 0.146f) * h;
  // The user faces -Z, so their left is -X.
  in.left_controller.position_ws = {-(half_shoulders + arm), shoulder_y, -0.07f};
  in.right_controller.position_ws = {half_shoulders + arm, shoulder_y, -0.07f};
  SolveOutput out;
  for (int i = 0; i < 60; ++i) {
    ASSERT_EQ(solver.step(1.f / 60.f, in, out), InputError::ok);
  }
  // By hand: segment COM heights in the T-pose (metres above the floor), de Leva fractions.
  const auto& t = segment_parameters(Sex::male);
  const float hip = 0.530f * h, neck = 0.818f * h, chin = 0.870f * h;
  const float trunk = neck - hip;
  const float navel = hip + (1.f - 0.401f - 0.357f) * trunk, xiphoid = navel + 0.357f * trunk;
  const float knee = 0.285f * h, ankle = 0.039f * h;
  const float eye_h = solver.params().eye_height_ratio * h;
  (void)eye_h;
  struct Part {
    Segment s;
    float y;
    float count;
  };
  const Part parts[] = {
      {Segment::head, h + t[0].com_from_proximal * (chin - h), 1.f},
      {Segment::upper_trunk, neck + t[1].com_from_proximal * (xiphoid - neck), 1.f},
      {Segment::middle_trunk, xiphoid + t[2].com_from_proximal * (navel - xiphoid), 1.f},
      {Segment::lower_trunk, navel + t[3].com_from_proximal * (hip - navel), 1.f},
      {Segment::upper_arm, shoulder_y, 2.f},
      {Segment::forearm, shoulder_y, 2.f},
      {Segment::hand, shoulder_y, 2.f},
      {Segment::thigh, hip + t[7].com_from_proximal * (knee - hip), 2.f},
      {Segment::shank, knee + t[8].com_from_proximal * (ankle - knee), 2.f},
      {Segment::foot, 0.f, 2.f},
  };
  float weighted = 0.f, mass = 0.f;
  for (const Part& part : parts) {
    weighted += segment_mass_kg(profile, part.s) * part.count * part.y;
    mass += segment_mass_kg(profile, part.s) * part.count;
  }
  EXPECT_NEAR(out.com_ws.y, weighted / mass, 0.01f);
  EXPECT_NEAR(out.com_ws.x, 0.f, 1e-3f);  // left-right symmetric
  // Sanity: standing COM height is about 55-58 % of stature.
  EXPECT_GT(out.com_ws.y / h, 0.53f);
  EXPECT_LT(out.com_ws.y / h, 0.60f);
}

}  // namespace
}  // namespace embody::core
