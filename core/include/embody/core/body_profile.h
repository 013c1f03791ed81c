// The user's body: sex, mass, stature, and de Leva's (1996) segment inertia parameters used for the
// centre of mass (the paper's §2.1 and Table 1).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace embody::core {

// The same values as the wire's (proto::Sex), so a conversion never swaps them.
enum class Sex : std::uint8_t { female = 0, male = 1 };

// What the user tells us (the paper's §3.1 menu: sex and weight) plus a stature.
// The defaults are de Leva's reference subjects (the paper's §2.1.1): male 73.0 kg, 1.741 m;
// female 61.9 kg, 1.735 m.
struct BodyProfile {
  Sex sex = Sex::male;
  float mass_kg = 73.0f;  // valid: finite, 20..300 kg
  // Stature; valid: finite, 1.0..2.5 m. With CalibrationMode::scale_to_user it is replaced by the
  // stature measured from the HMD at calibration.
  float height_m = 1.741f;

  static BodyProfile average_male() { return {Sex::male, 73.0f, 1.741f}; }
  static BodyProfile average_female() { return {Sex::female, 61.9f, 1.735f}; }
};

enum class ProfileError : std::uint8_t {
  ok = 0,
  bad_mass,    // mass_kg is not finite or outside 20..300 kg
  bad_height,  // height_m is not finite or outside 1.0..2.5 m
  bad_sex,     // sex is not male or female
};
std::string_view to_string(ProfileError error);
ProfileError validate(const BodyProfile& profile);

// The segments whose masses make up the centre of mass. Each limb segment exists twice (left and
// right) in the body.
enum class Segment : std::uint8_t {
  head = 0,
  upper_trunk,   // de Leva UPT: cervicale (C7) to xiphoid
  middle_trunk,  // de Leva MPT: xiphoid to omphalion (navel)
  lower_trunk,   // de Leva LPT: omphalion to mid hip joint centres
  upper_arm,
  forearm,
  hand,
  thigh,
  shank,
  foot,
};
inline constexpr int kSegmentTypeCount = 10;

struct SegmentParameters {
  // Mass as a fraction of body mass (the paper's Table 1 = de Leva 1996 Table 4), e.g. 0.0694.
  float mass_fraction;
  // Where the segment's own COM lies from its proximal end point, as a fraction of the segment's
  // length (de Leva 1996 Table 4, "CM position"; head and trunk parts measured from the cranial
  // end, limbs from the proximal joint, the foot from the heel).
  float com_from_proximal;
};

// The table for one sex, indexed by Segment. Mass fractions are the paper's Table 1 values; the
// female trunk uses its three parts (15.54 + 14.65 + 12.47 = 42.66 %), not the 45.57 % row. The
// fractions do not sum exactly to 1 (male 99.99 %, female 100.08 %); the COM divides by the
// sum of segment masses (the paper's §2.1: COM = Σ m_i P_i / Σ m_i), so this only rescales the
// total mass.
const std::array<SegmentParameters, kSegmentTypeCount>& segment_parameters(Sex sex);

// Mass in kg of one segment of the given type for this profile.
float segment_mass_kg(const BodyProfile& profile, Segment segment);

// Total mass of the 16 segments (head, three trunk parts, two of each limb segment), kg.
float total_segment_mass_kg(const BodyProfile& profile);

}  // namespace embody::core
