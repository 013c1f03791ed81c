// The features of motion matching: what the headset and controllers showed over the last 0.2 s,
// and where the avatar's feet are, in the HMD's heading space (motion_database.h has the layout
// and the units). The database builder and the solver compute them with this same code, so a
// query and a captured frame are measured alike (docs/motion-matching.md, "Features").
#pragma once

#include <array>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "embody/core/motion_database.h"

namespace embody::core {

// The HMD's heading: its forward (-Z) on the ground, from forward - up * forward.y so that looking
// straight up or down still has one (the solver's body heading uses the same formula). A unit
// horizontal vector; `fallback` when the HMD is degenerate.
glm::vec3 hmd_heading(const glm::quat& hmd_orientation_ws, const glm::vec3& fallback);

// A fixed ring of the last tracked samples (no allocation). Windows longer than the ring spans
// (0.2 s needs 24 samples at 120 Hz; the ring holds 32) shrink to what it holds.
class MatchFeatureHistory {
 public:
  static constexpr int kCapacity = 32;
  static constexpr float kShortWindowS = 0.1f;
  static constexpr float kLongWindowS = 0.2f;

  // Forgets everything: the next features() sees a body that has been still.
  void reset(const glm::vec3& hmd_ws, const glm::vec3& heading_ws, const glm::vec3& left_wrist_ws,
             const glm::vec3& right_wrist_ws);
  // Appends this tick's sample, `dt_s` after the previous one.
  void push(float dt_s, const glm::vec3& hmd_ws, const glm::vec3& heading_ws,
            const glm::vec3& left_wrist_ws, const glm::vec3& right_wrist_ws);
  // The raw features (kMatchFeatureCount values) of the newest sample, lengths divided by
  // `eye_height_m` (the standing eye height above the floor), heights above `ground_y_m`;
  // `ankles_ws` are the avatar's current ankle joints (the feet's features).
  void features(float eye_height_m, float ground_y_m, const std::array<glm::vec3, 2>& ankles_ws,
                float* out) const;

 private:
  struct Sample {
    float dt_s = 0.f;  // time since the sample before it (0 for the first after a reset)
    glm::vec3 hmd_ws{0.f};
    glm::vec3 heading_ws{0.f, 0.f, -1.f};
    glm::vec3 left_ws{0.f};
    glm::vec3 right_ws{0.f};
  };
  // The sample `window_s` before the newest, interpolated; the oldest held if the ring is shorter.
  // `span_s` gets the time actually covered.
  Sample at_age(float window_s, float& span_s) const;

  std::array<Sample, kCapacity> ring_{};
  int newest_ = 0;
  int count_ = 0;
};

}  // namespace embody::core
