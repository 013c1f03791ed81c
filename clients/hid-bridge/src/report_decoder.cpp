#include "embody/hid_bridge/report_decoder.h"

#include <bit>
#include <cmath>
#include <cstring>

namespace embody::hid_bridge {
namespace {

// Assembles an unsigned integer of `n` bytes in the report's byte order.
std::uint64_t read_bits(const std::uint8_t* p, std::size_t n, Endian endian) noexcept {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t idx = endian == Endian::kLittle ? n - 1 - i : i;
    v = (v << 8) | p[idx];
  }
  return v;
}

double read_scalar(const std::uint8_t* p, ScalarType type, Endian endian) noexcept {
  const std::uint64_t bits = read_bits(p, size_of(type), endian);
  switch (type) {
    case ScalarType::kU8:
      return static_cast<double>(static_cast<std::uint8_t>(bits));
    case ScalarType::kI8:
      return static_cast<double>(static_cast<std::int8_t>(bits));
    case ScalarType::kU16:
      return static_cast<double>(static_cast<std::uint16_t>(bits));
    case ScalarType::kI16:
      return static_cast<double>(static_cast<std::int16_t>(bits));
    case ScalarType::kU32:
      return static_cast<double>(static_cast<std::uint32_t>(bits));
    case ScalarType::kI32:
      return static_cast<double>(static_cast<std::int32_t>(bits));
    case ScalarType::kF32:
      return static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(bits)));
    case ScalarType::kF64:
      return std::bit_cast<double>(bits);
  }
  return 0.0;
}

double read_component(std::span<const std::uint8_t> report, const FieldRun& run, std::size_t i,
                      Endian endian) noexcept {
  return read_scalar(report.data() + run.offset + i * size_of(run.type), run.type, endian) *
         run.scale;
}

glm::vec3 axis_vector(std::uint8_t axis) noexcept {
  glm::vec3 v{0.f};
  v[axis] = 1.f;
  return v;
}

}  // namespace

std::string_view to_string(ReportStatus status) noexcept {
  switch (status) {
    case ReportStatus::kOk:
      return "ok";
    case ReportStatus::kWrongReportId:
      return "wrong_report_id";
    case ReportStatus::kTooShort:
      return "too_short";
  }
  return "?";
}

glm::vec3 map_position(const AxisMap& map, const glm::vec3& device) noexcept {
  glm::vec3 out;
  for (int i = 0; i < 3; ++i) {
    out[i] = static_cast<float>(map.sign[i]) * device[map.source[i]];
  }
  return out;
}

glm::quat map_rotation(const AxisMap& map, const glm::quat& device) noexcept {
  const glm::vec3 v = map_position(map, glm::vec3(device.x, device.y, device.z)) *
                      static_cast<float>(map.determinant());
  return glm::quat(device.w, v.x, v.y, v.z);
}

glm::quat euler_to_quat(const std::array<std::uint8_t, 3>& axes,
                        const std::array<double, 3>& angles_rad) noexcept {
  glm::quat q(1.f, 0.f, 0.f, 0.f);
  for (std::size_t i = 0; i < 3; ++i) {
    q = q * glm::angleAxis(static_cast<float>(angles_rad[i]), axis_vector(axes[i]));
  }
  return q;
}

ReportStatus decode_report(const Profile& profile, std::span<const std::uint8_t> report,
                           PointSamples& out) noexcept {
  if (profile.report_id != 0 && (report.empty() || report[0] != profile.report_id)) {
    return ReportStatus::kWrongReportId;
  }
  if (report.size() < profile.report_bytes)
    return ReportStatus::kTooShort;

  for (std::size_t i = 0; i < kPointCount; ++i) {
    const PointLayout& layout = profile.points[i];
    PointSample sample;
    if (!layout.present) {
      out[i] = sample;
      continue;
    }
    bool valid = true;
    if (layout.valid)
      valid = ((report[layout.valid->offset] >> layout.valid->bit) & 1u) != 0;

    glm::vec3 position_device{0.f};
    if (valid && layout.has_position) {
      for (std::size_t c = 0; c < 3; ++c) {
        const double v = read_component(report, layout.position, c, profile.endian);
        if (!std::isfinite(v) || std::abs(v) > kMaxTrackingPositionAbsM)
          valid = false;
        position_device[static_cast<glm::length_t>(c)] = static_cast<float>(v);
      }
    }

    glm::quat orientation_device(1.f, 0.f, 0.f, 0.f);
    const OrientationLayout& o = layout.orientation;
    if (valid && o.kind == OrientationKind::kQuaternion) {
      std::array<double, 4> xyzw{};
      double norm2 = 0.0;
      for (std::size_t c = 0; c < 4; ++c) {
        xyzw[c] = read_component(report, o.field, o.quat_index[c], profile.endian);
        norm2 += xyzw[c] * xyzw[c];
      }
      const double norm = std::sqrt(norm2);
      if (!std::isfinite(norm) || std::abs(norm - 1.0) > kQuaternionNormSlack) {
        valid = false;
      } else {
        orientation_device =
            glm::quat(static_cast<float>(xyzw[3] / norm), static_cast<float>(xyzw[0] / norm),
                      static_cast<float>(xyzw[1] / norm), static_cast<float>(xyzw[2] / norm));
      }
    } else if (valid && o.kind == OrientationKind::kEuler) {
      std::array<double, 3> angles{};
      for (std::size_t c = 0; c < 3; ++c) {
        angles[c] = read_component(report, o.field, c, profile.endian);
        if (!std::isfinite(angles[c]) || std::abs(angles[c]) > 1000.0)
          valid = false;
      }
      if (valid)
        orientation_device = euler_to_quat(o.euler_axes, angles);
    }

    if (valid) {
      sample.valid = true;
      sample.position_ts = map_position(layout.frame, position_device);
      sample.orientation_ts = glm::normalize(map_rotation(layout.frame, orientation_device));
    }
    out[i] = sample;
  }
  return ReportStatus::kOk;
}

}  // namespace embody::hid_bridge
