// Shared GoogleTest helpers for Embody's suites.
#pragma once

#include <gtest/gtest.h>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

// Compare two glm::vec3 component-wise within an absolute tolerance (metres for positions).
#define EXPECT_VEC3_NEAR(actual, expected, tolerance)                      \
  do {                                                                     \
    const glm::vec3 embody_a_ = (actual);                                  \
    const glm::vec3 embody_e_ = (expected);                                \
    EXPECT_NEAR(embody_a_.x, embody_e_.x, (tolerance)) << "x of " #actual; \
    EXPECT_NEAR(embody_a_.y, embody_e_.y, (tolerance)) << "y of " #actual; \
    EXPECT_NEAR(embody_a_.z, embody_e_.z, (tolerance)) << "z of " #actual; \
  } while (0)

// Compare two rotations by the angle between them (radians), so q and -q count as equal.
#define EXPECT_QUAT_NEAR(actual, expected, tolerance_rad)                                   \
  do {                                                                                      \
    const glm::quat embody_a_ = (actual);                                                   \
    const glm::quat embody_e_ = (expected);                                                 \
    const float embody_d_ = glm::clamp(glm::abs(glm::dot(embody_a_, embody_e_)), 0.f, 1.f); \
    EXPECT_LE(2.f * std::acos(embody_d_), (tolerance_rad)) << #actual " vs " #expected;     \
  } while (0)
