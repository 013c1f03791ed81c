#include "embody/hid_bridge/calibration.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace embody::hid_bridge {
namespace {

constexpr std::size_t kHmd = 0, kLeft = 1, kRight = 2;
const glm::vec3 kUp{0.f, 1.f, 0.f};

glm::quat yaw_quat(float yaw_rad) {
  return glm::angleAxis(yaw_rad, kUp);
}

// Yaw about +Y that turns horizontal direction `from` onto horizontal direction `to`.
float yaw_between(glm::vec3 from, glm::vec3 to) {
  const float a_from = std::atan2(-from.x, -from.z);  // heading, 0 = looking down -Z
  const float a_to = std::atan2(-to.x, -to.z);
  return a_to - a_from;
}

}  // namespace

PointSample DeviceCalibration::apply(std::size_t point, const PointSample& s) const noexcept {
  if (!s.valid)
    return s;
  const glm::quat r = yaw_quat(yaw_rad);
  PointSample out;
  out.valid = true;
  out.position_ts = r * s.position_ts + translation_ws;  // now world space
  out.orientation_ts = glm::normalize(r * s.orientation_ts * orientation_offset[point]);
  return out;
}

CalibrationResult calibrate_standing(const std::vector<StandingSample>& samples,
                                     const CalibrationOptions& options) {
  CalibrationResult result;
  result.devices.resize(samples.size());
  std::optional<glm::vec3> hmd_ws;

  auto finish_offsets = [&](DeviceCalibration& cal, const PointSamples& pts) {
    if (!options.orientation_offsets)
      return;
    const glm::quat r = yaw_quat(cal.yaw_rad);
    for (std::size_t i = 0; i < kPointCount; ++i) {
      if (pts[i].valid)
        cal.orientation_offset[i] = glm::inverse(r * pts[i].orientation_ts);
    }
  };

  // Pass 1: devices that track the HMD.
  for (std::size_t d = 0; d < samples.size(); ++d) {
    const PointSamples& pts = samples[d].points;
    DeviceCalibration& cal = result.devices[d];
    cal.profile = samples[d].profile;
    if (!pts[kHmd].valid)
      continue;
    glm::vec3 forward = pts[kHmd].orientation_ts * glm::vec3(0.f, 0.f, -1.f);
    forward.y = 0.f;
    if (glm::length(forward) < 0.2f) {
      result.error =
          samples[d].profile + ": the HMD looks (nearly) straight up or down; look ahead";
      return result;
    }
    cal.yaw_rad = yaw_between(forward, glm::vec3(0.f, 0.f, -1.f));
    const glm::vec3 p = yaw_quat(cal.yaw_rad) * pts[kHmd].position_ts;
    cal.translation_ws =
        glm::vec3(-p.x, options.eye_height_m ? *options.eye_height_m - p.y : 0.f, -p.z);
    hmd_ws = p + cal.translation_ws;
    finish_offsets(cal, pts);
  }
  // Pass 2: hands-only devices.
  for (std::size_t d = 0; d < samples.size(); ++d) {
    const PointSamples& pts = samples[d].points;
    DeviceCalibration& cal = result.devices[d];
    if (pts[kHmd].valid)
      continue;
    if (!pts[kLeft].valid || !pts[kRight].valid) {
      result.error = samples[d].profile +
                     ": needs the HMD or both hands tracked in the standing pose to calibrate";
      return result;
    }
    glm::vec3 across = pts[kRight].position_ts - pts[kLeft].position_ts;
    across.y = 0.f;
    if (glm::length(across) < 0.05f) {
      result.error = samples[d].profile +
                     ": the hands are too close together; let them hang at "
                     "your sides";
      return result;
    }
    // The facing direction is left -> right turned +90 degrees about +Y (+X turns onto -Z).
    cal.yaw_rad = yaw_between(glm::vec3(across.z, 0.f, -across.x), glm::vec3(0.f, 0.f, -1.f));
    const glm::vec3 mid =
        yaw_quat(cal.yaw_rad) * (0.5f * (pts[kLeft].position_ts + pts[kRight].position_ts));
    const glm::vec3 target =
        hmd_ws ? glm::vec3(hmd_ws->x, hmd_ws->y * kWristToEyeHeightRatio, hmd_ws->z)
               : glm::vec3(0.f, mid.y, 0.f);
    cal.translation_ws = target - mid;
    finish_offsets(cal, pts);
  }
  return result;
}

void save_calibration(const std::filesystem::path& path,
                      const std::vector<DeviceCalibration>& devices) {
  nlohmann::ordered_json root;
  root["format"] = "embody-hid-calibration";
  root["version"] = 1;
  nlohmann::ordered_json devs = nlohmann::ordered_json::object();
  for (const DeviceCalibration& c : devices) {
    nlohmann::ordered_json d;
    d["yaw_deg"] = static_cast<double>(c.yaw_rad) * 180.0 / 3.14159265358979323846;
    d["translation_m"] = {c.translation_ws.x, c.translation_ws.y, c.translation_ws.z};
    nlohmann::ordered_json offsets;
    for (std::size_t i = 0; i < kPointCount; ++i) {
      const glm::quat& q = c.orientation_offset[i];
      offsets[std::string(kPointNames[i])] = {q.x, q.y, q.z, q.w};
    }
    d["orientation_offsets"] = offsets;
    devs[c.profile] = d;
  }
  root["devices"] = devs;
  std::ofstream out(path);
  out << root.dump(2) << "\n";
  if (!out)
    throw std::runtime_error(path.string() + ": cannot write the calibration");
}

std::vector<DeviceCalibration> load_calibration(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error(path.string() + ": cannot open the calibration");
  std::ostringstream text;
  text << in.rdbuf();
  const nlohmann::json root = nlohmann::json::parse(text.str(), nullptr, false);
  auto bad = [&](const std::string& why) { return std::runtime_error(path.string() + ": " + why); };
  if (root.is_discarded() || !root.is_object())
    throw bad("not a JSON object");
  if (root.value("format", "") != "embody-hid-calibration" || root.value("version", 0) != 1) {
    throw bad("format must be \"embody-hid-calibration\", version 1");
  }
  if (!root.contains("devices") || !root["devices"].is_object())
    throw bad("devices: missing");
  std::vector<DeviceCalibration> out;
  for (const auto& [name, d] : root["devices"].items()) {
    DeviceCalibration c;
    c.profile = name;
    const std::string where = "devices." + name;
    try {
      c.yaw_rad =
          static_cast<float>(d.at("yaw_deg").get<double>() * 3.14159265358979323846 / 180.0);
      const auto& t = d.at("translation_m");
      if (!t.is_array() || t.size() != 3)
        throw bad(where + ".translation_m: needs [x, y, z]");
      c.translation_ws = glm::vec3(t[0].get<float>(), t[1].get<float>(), t[2].get<float>());
      const auto& offsets = d.at("orientation_offsets");
      for (std::size_t i = 0; i < kPointCount; ++i) {
        const auto& q = offsets.at(std::string(kPointNames[i]));
        if (!q.is_array() || q.size() != 4)
          throw bad(where + ": offsets need [x, y, z, w]");
        const glm::quat g(q[3].get<float>(), q[0].get<float>(), q[1].get<float>(),
                          q[2].get<float>());
        if (std::abs(glm::length(g) - 1.f) > 1e-3f)
          throw bad(where + ": offset not unit length");
        c.orientation_offset[i] = glm::normalize(g);
      }
    } catch (const nlohmann::json::exception& e) {
      throw bad(where + ": " + e.what());
    }
    out.push_back(c);
  }
  return out;
}

}  // namespace embody::hid_bridge
