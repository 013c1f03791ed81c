// Feature group weights from JSON (match_database.h).
#include <stdexcept>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "embody/eval/match_database.h"

namespace embody::eval {

core::MatchFeatureWeights match_weights_json(std::string_view json_text) {
  const nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) {
    throw std::runtime_error("database weights must be a JSON object of group: weight");
  }
  core::MatchFeatureWeights w;
  const std::pair<const char*, float*> fields[] = {
      {"head_height", &w.head_height},     {"head_velocity", &w.head_velocity},
      {"yaw_rate", &w.yaw_rate},           {"hands", &w.hands},
      {"hand_velocity", &w.hand_velocity}, {"feet", &w.feet}};
  for (const auto& [name, value] : doc.items()) {
    bool known = false;
    for (const auto& [field, target] : fields) {
      if (name == field && value.is_number() && value.get<double>() >= 0.0) {
        *target = value.get<float>();
        known = true;
      }
    }
    if (!known) {
      throw std::runtime_error("database weight '" + name +
                               "' is not a group name with a weight >= 0");
    }
  }
  return w;
}

}  // namespace embody::eval
