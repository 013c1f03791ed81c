// proto/spec/segment_masses.json (the web viewer's centre-of-mass estimate) holds the same de Leva
// mass fractions as the solver (core/src/body_profile.cpp), segment by segment.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "embody/core/body_profile.h"

namespace {

using embody::core::segment_parameters;
using embody::core::Sex;

nlohmann::json load_spec() {
  std::ifstream in(EMBODY_SEGMENT_MASSES_JSON);
  return nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
}

TEST(SegmentMassSpec, HasTheSolversMassFractionForEverySegmentAndSex) {
  const nlohmann::json spec = load_spec();
  ASSERT_TRUE(spec.is_object()) << EMBODY_SEGMENT_MASSES_JSON;
  ASSERT_EQ(spec["segments"].size(), std::size_t{embody::core::kSegmentTypeCount});
  for (const auto& [name, sex] : {std::pair{"male", Sex::male}, std::pair{"female", Sex::female}}) {
    const auto& fractions = spec["mass_fraction"][name];
    const auto& table = segment_parameters(sex);
    ASSERT_EQ(fractions.size(), table.size()) << name;
    for (std::size_t i = 0; i < table.size(); ++i) {
      // The JSON holds the decimal of the table (four places); the table is float.
      EXPECT_NEAR(fractions[i].get<double>(), table[i].mass_fraction, 1e-7)
          << name << " " << spec["segments"][i].get<std::string>();
    }
  }
}

}  // namespace
