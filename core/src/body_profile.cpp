#include "embody/core/body_profile.h"

#include <cmath>

namespace embody::core {
namespace {

// Mass fractions: de Leva 1996, Table 4, which the paper's Table 1 reproduces with two misprints:
// the upper trunk (male 15.95 %, female 15.54 %; de Leva: 15.96 % and 15.45 %) and the female
// trunk (45.57 %; de Leva: 42.57 %, the sum of its three parts). With de Leva's values the tables
// sum to 100.00 % (male) and 99.99 % (female) of the body mass. COM positions: de Leva 1996 Table 4
// longitudinal CM position, % of segment length from the proximal (cranial for head and trunk
// parts) end point. Indexed by Segment.
constexpr std::array<SegmentParameters, kSegmentTypeCount> kMale = {{
    {0.0694f, 0.5976f},  // head (vertex -> gonion midpoint, from vertex)
    {0.1596f, 0.2999f},  // upper trunk (C7 -> xiphoid)
    {0.1633f, 0.4502f},  // middle trunk (xiphoid -> navel)
    {0.1117f, 0.6115f},  // lower trunk (navel -> mid hip joints)
    {0.0271f, 0.5772f},  // upper arm
    {0.0162f, 0.4574f},  // forearm
    {0.0061f, 0.7900f},  // hand (wrist -> 3rd metacarpale)
    {0.1416f, 0.4095f},  // thigh
    {0.0433f, 0.4459f},  // shank
    {0.0137f, 0.4415f},  // foot (heel -> toe tip)
}};
constexpr std::array<SegmentParameters, kSegmentTypeCount> kFemale = {{
    {0.0668f, 0.5894f},
    {0.1545f, 0.2077f},
    {0.1465f, 0.4512f},
    {0.1247f, 0.4920f},
    {0.0255f, 0.5754f},
    {0.0138f, 0.4559f},
    {0.0056f, 0.7474f},
    {0.1478f, 0.3612f},
    {0.0481f, 0.4416f},
    {0.0129f, 0.4014f},
}};

}  // namespace

std::string_view to_string(ProfileError error) {
  switch (error) {
    case ProfileError::ok:
      return "ok";
    case ProfileError::bad_mass:
      return "bad_mass";
    case ProfileError::bad_height:
      return "bad_height";
    case ProfileError::bad_sex:
      return "bad_sex";
  }
  return "unknown";
}

ProfileError validate(const BodyProfile& profile) {
  if (profile.sex != Sex::male && profile.sex != Sex::female) {
    return ProfileError::bad_sex;
  }
  if (!std::isfinite(profile.mass_kg) || profile.mass_kg < 20.f || profile.mass_kg > 300.f) {
    return ProfileError::bad_mass;
  }
  if (!std::isfinite(profile.height_m) || profile.height_m < 1.f || profile.height_m > 2.5f) {
    return ProfileError::bad_height;
  }
  return ProfileError::ok;
}

const std::array<SegmentParameters, kSegmentTypeCount>& segment_parameters(Sex sex) {
  return sex == Sex::female ? kFemale : kMale;
}

float segment_mass_kg(const BodyProfile& profile, Segment segment) {
  return segment_parameters(profile.sex)[std::size_t(segment)].mass_fraction * profile.mass_kg;
}

float total_segment_mass_kg(const BodyProfile& profile) {
  float sum = 0.f;
  for (int i = 0; i < kSegmentTypeCount; ++i) {
    const auto segment = static_cast<Segment>(i);
    const bool paired = i >= int(Segment::upper_arm);
    sum += segment_mass_kg(profile, segment) * (paired ? 2.f : 1.f);
  }
  return sum;
}

}  // namespace embody::core
