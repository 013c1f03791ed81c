// Profile JSON -> Profile. Every error names the field by its JSON path so a profile author can
// find it; unknown fields are errors too (a misspelt "ofset" must not silently fall back to a
// default).
#include "embody/hid_bridge/profile.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

namespace embody::hid_bridge {
namespace {

using nlohmann::json;

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& reason) const {
    throw ProfileError(source_, field.empty() ? "(top level)" : field, reason);
  }

  static std::string join(const std::string& base, std::string_view key) {
    return base.empty() ? std::string(key) : base + "." + std::string(key);
  }

  void expect_object(const json& j, const std::string& path) const {
    if (!j.is_object())
      fail(path, "must be a JSON object");
  }

  void allow_only(const json& j, const std::string& path,
                  std::initializer_list<std::string_view> keys) const {
    for (const auto& [key, value] : j.items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        std::string allowed;
        for (std::string_view k : keys)
          allowed += (allowed.empty() ? "" : ", ") + std::string(k);
        fail(join(path, key), "unknown field (allowed here: " + allowed + ")");
      }
    }
  }

  const json& require(const json& j, const std::string& path, std::string_view key) const {
    auto it = j.find(key);
    if (it == j.end())
      fail(join(path, key), "required field is missing");
    return *it;
  }

  std::string string_of(const json& j, const std::string& path) const {
    if (!j.is_string())
      fail(path, "must be a string");
    return j.get<std::string>();
  }

  double number_of(const json& j, const std::string& path) const {
    if (!j.is_number())
      fail(path, "must be a number");
    const double v = j.get<double>();
    if (!std::isfinite(v))
      fail(path, "must be finite");
    return v;
  }

  // Integers may be JSON numbers or "0x..." hex strings (USB ids are usually written in hex).
  std::int64_t integer_of(const json& j, const std::string& path, std::int64_t lo,
                          std::int64_t hi) const {
    std::int64_t v = 0;
    if (j.is_number_integer()) {
      v = j.get<std::int64_t>();
    } else if (j.is_string()) {
      const std::string s = j.get<std::string>();
      if (s.size() < 3 || s.size() > 10 || (s.rfind("0x", 0) != 0 && s.rfind("0X", 0) != 0) ||
          s.find_first_not_of("0123456789abcdefABCDEF", 2) != std::string::npos) {
        fail(path, "must be an integer or a hex string like \"0x1209\", got \"" + s + "\"");
      }
      v = std::stoll(s.substr(2), nullptr, 16);
    } else {
      fail(path, "must be an integer");
    }
    if (v < lo || v > hi) {
      fail(path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                     std::to_string(v));
    }
    return v;
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

ScalarType parse_type(const Reader& r, const json& j, const std::string& path) {
  const std::string s = r.string_of(j, path);
  static constexpr std::array<std::pair<std::string_view, ScalarType>, 8> kTypes = {{
      {"u8", ScalarType::kU8},
      {"i8", ScalarType::kI8},
      {"u16", ScalarType::kU16},
      {"i16", ScalarType::kI16},
      {"u32", ScalarType::kU32},
      {"i32", ScalarType::kI32},
      {"f32", ScalarType::kF32},
      {"f64", ScalarType::kF64},
  }};
  for (const auto& [name, type] : kTypes) {
    if (s == name)
      return type;
  }
  r.fail(path, "unknown type \"" + s + "\" (use u8, i8, u16, i16, u32, i32, f32 or f64)");
}

FieldRun parse_run(const Reader& r, const json& j, const std::string& path) {
  FieldRun run;
  run.offset = static_cast<std::size_t>(
      r.integer_of(r.require(j, path, "offset"), Reader::join(path, "offset"), 0, 65535));
  run.type = parse_type(r, r.require(j, path, "type"), Reader::join(path, "type"));
  if (auto it = j.find("scale"); it != j.end()) {
    run.scale = r.number_of(*it, Reader::join(path, "scale"));
    if (run.scale == 0.0)
      r.fail(Reader::join(path, "scale"), "must not be zero");
  }
  return run;
}

// "+x" / "-z" ... three of them, each device axis used once.
AxisMap parse_frame(const Reader& r, const json& j, const std::string& path) {
  r.expect_object(j, path);
  r.allow_only(j, path, {"axes", "handedness"});
  const std::string axes_path = Reader::join(path, "axes");
  const json& axes = r.require(j, path, "axes");
  if (!axes.is_array() || axes.size() != 3) {
    r.fail(axes_path, "must be an array of three axes like [\"+x\", \"-z\", \"+y\"]");
  }
  AxisMap map;
  std::array<bool, 3> used{};
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string item_path = axes_path + "[" + std::to_string(i) + "]";
    const std::string s = r.string_of(axes[i], item_path);
    if (s.size() != 2 || (s[0] != '+' && s[0] != '-') || s[1] < 'x' || s[1] > 'z') {
      r.fail(item_path, "must be one of +x, -x, +y, -y, +z, -z, got \"" + s + "\"");
    }
    const auto axis = static_cast<std::uint8_t>(s[1] - 'x');
    if (used[axis])
      r.fail(item_path, std::string("device axis ") + s[1] + " is used twice");
    used[axis] = true;
    map.source[i] = axis;
    map.sign[i] = s[0] == '+' ? std::int8_t{1} : std::int8_t{-1};
  }
  const std::string hand_path = Reader::join(path, "handedness");
  const std::string hand = r.string_of(r.require(j, path, "handedness"), hand_path);
  if (hand != "right" && hand != "left")
    r.fail(hand_path, "must be \"right\" or \"left\"");
  const int expected = hand == "right" ? 1 : -1;
  if (map.determinant() != expected) {
    r.fail(axes_path, "these axes map a " + std::string(expected == 1 ? "left" : "right") +
                          "-handed device frame onto the protocol's right-handed one, but "
                          "handedness says \"" +
                          hand + "\": negate one axis or fix handedness");
  }
  return map;
}

OrientationLayout parse_orientation(const Reader& r, const json& j, const std::string& path) {
  r.expect_object(j, path);
  OrientationLayout o;
  const std::string kind = r.string_of(r.require(j, path, "kind"), Reader::join(path, "kind"));
  if (kind == "quaternion") {
    r.allow_only(j, path, {"kind", "offset", "type", "scale", "order"});
    o.kind = OrientationKind::kQuaternion;
    o.field = parse_run(r, j, path);
    const std::string order_path = Reader::join(path, "order");
    const std::string order = r.string_of(r.require(j, path, "order"), order_path);
    std::array<bool, 4> seen{};
    if (order.size() != 4)
      r.fail(order_path, "must name x, y, z and w once each, like \"xyzw\"");
    for (std::size_t i = 0; i < 4; ++i) {
      const std::size_t c = std::string_view("xyzw").find(order[i]);
      if (c == std::string_view::npos || seen[c]) {
        r.fail(order_path,
               "must name x, y, z and w once each, like \"xyzw\", got \"" + order + "\"");
      }
      seen[c] = true;
      o.quat_index[c] = static_cast<std::uint8_t>(i);
    }
  } else if (kind == "euler") {
    r.allow_only(j, path, {"kind", "offset", "type", "scale", "order", "unit"});
    o.kind = OrientationKind::kEuler;
    o.field = parse_run(r, j, path);
    const std::string order_path = Reader::join(path, "order");
    const std::string order = r.string_of(r.require(j, path, "order"), order_path);
    std::array<bool, 3> seen{};
    if (order.size() != 3)
      r.fail(order_path, "must name x, y and z once each, like \"yxz\"");
    for (std::size_t i = 0; i < 3; ++i) {
      const std::size_t a = std::string_view("xyz").find(order[i]);
      if (a == std::string_view::npos || seen[a]) {
        r.fail(order_path, "must name x, y and z once each, like \"yxz\", got \"" + order + "\"");
      }
      seen[a] = true;
      o.euler_axes[i] = static_cast<std::uint8_t>(a);
    }
    const std::string unit_path = Reader::join(path, "unit");
    const std::string unit = r.string_of(r.require(j, path, "unit"), unit_path);
    if (unit == "deg") {
      o.field.scale *= 3.14159265358979323846 / 180.0;
    } else if (unit != "rad") {
      r.fail(unit_path, "must be \"deg\" or \"rad\"");
    }
  } else {
    r.fail(Reader::join(path, "kind"), "must be \"quaternion\" or \"euler\", got \"" + kind + "\"");
  }
  return o;
}

void check_fits(const Reader& r, const std::string& path, std::size_t end, std::size_t bytes) {
  if (end > bytes) {
    r.fail(path,
           "ends at byte " + std::to_string(end) + ", beyond report.size " + std::to_string(bytes));
  }
}

}  // namespace

std::size_t size_of(ScalarType type) noexcept {
  switch (type) {
    case ScalarType::kU8:
    case ScalarType::kI8:
      return 1;
    case ScalarType::kU16:
    case ScalarType::kI16:
      return 2;
    case ScalarType::kU32:
    case ScalarType::kI32:
    case ScalarType::kF32:
      return 4;
    case ScalarType::kF64:
      return 8;
  }
  return 1;
}

std::string_view to_string(ScalarType type) noexcept {
  switch (type) {
    case ScalarType::kU8:
      return "u8";
    case ScalarType::kI8:
      return "i8";
    case ScalarType::kU16:
      return "u16";
    case ScalarType::kI16:
      return "i16";
    case ScalarType::kU32:
      return "u32";
    case ScalarType::kI32:
      return "i32";
    case ScalarType::kF32:
      return "f32";
    case ScalarType::kF64:
      return "f64";
  }
  return "?";
}

int AxisMap::determinant() const noexcept {
  // The permutation's parity times the product of the signs.
  int inversions = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      if (source[i] > source[j])
        ++inversions;
    }
  }
  const int parity = inversions % 2 == 0 ? 1 : -1;
  return parity * sign[0] * sign[1] * sign[2];
}

ProfileError::ProfileError(std::string file, std::string field, std::string reason)
    : std::runtime_error(file + ": " + field + ": " + reason),
      file_(std::move(file)),
      field_(std::move(field)),
      reason_(std::move(reason)) {}

Profile parse_profile(std::string_view json_text, std::string_view source) {
  const Reader r{std::string(source)};
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::parse_error& e) {
    r.fail("", std::string("not valid JSON (") + e.what() + ")");
  }
  r.expect_object(root, "");
  r.allow_only(root, "",
               {"format", "version", "name", "description", "match", "report", "timeout_s", "frame",
                "init", "points"});

  if (r.string_of(r.require(root, "", "format"), "format") != "embody-hid-profile") {
    r.fail("format", "must be \"embody-hid-profile\"");
  }
  if (r.integer_of(r.require(root, "", "version"), "version", 0, 1000) != 1) {
    r.fail("version", "only version 1 is understood");
  }

  Profile p;
  p.source = std::string(source);
  p.name = r.string_of(r.require(root, "", "name"), "name");
  if (p.name.empty() || p.name.size() > 64 ||
      p.name.find_first_not_of(
          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") !=
          std::string::npos) {
    r.fail("name", "must be 1-64 characters of [A-Za-z0-9_-], got \"" + p.name + "\"");
  }
  if (auto it = root.find("description"); it != root.end()) {
    p.description = r.string_of(*it, "description");
  }

  // match
  const json& match = r.require(root, "", "match");
  r.expect_object(match, "match");
  r.allow_only(match, "match", {"vendor_id", "product_id", "usage_page", "usage", "interface"});
  auto u16 = [&](std::string_view key) -> std::optional<std::uint16_t> {
    auto it = match.find(key);
    if (it == match.end())
      return std::nullopt;
    return static_cast<std::uint16_t>(r.integer_of(*it, Reader::join("match", key), 0, 0xFFFF));
  };
  p.match.vendor_id = u16("vendor_id");
  p.match.product_id = u16("product_id");
  p.match.usage_page = u16("usage_page");
  p.match.usage = u16("usage");
  if (auto it = match.find("interface"); it != match.end()) {
    p.match.interface_number = static_cast<int>(r.integer_of(*it, "match.interface", 0, 255));
  }
  if (!p.match.vendor_id && !p.match.usage_page) {
    r.fail("match", "give vendor_id (with product_id) or usage_page, or every device would match");
  }
  if (p.match.product_id && !p.match.vendor_id) {
    r.fail("match.product_id", "a product id means nothing without vendor_id");
  }

  // report
  const json& report = r.require(root, "", "report");
  r.expect_object(report, "report");
  r.allow_only(report, "report", {"id", "size", "endian"});
  p.report_id = static_cast<std::uint8_t>(
      r.integer_of(r.require(report, "report", "id"), "report.id", 0, 255));
  p.report_bytes = static_cast<std::size_t>(
      r.integer_of(r.require(report, "report", "size"), "report.size", 1, 4096));
  if (auto it = report.find("endian"); it != report.end()) {
    const std::string e = r.string_of(*it, "report.endian");
    if (e == "big") {
      p.endian = Endian::kBig;
    } else if (e != "little") {
      r.fail("report.endian", "must be \"little\" or \"big\"");
    }
  }

  if (auto it = root.find("timeout_s"); it != root.end()) {
    p.timeout_s = r.number_of(*it, "timeout_s");
    if (p.timeout_s < 0.01 || p.timeout_s > 10.0)
      r.fail("timeout_s", "must be in [0.01, 10] s");
  }

  AxisMap default_frame;
  if (auto it = root.find("frame"); it != root.end())
    default_frame = parse_frame(r, *it, "frame");

  if (auto it = root.find("init"); it != root.end()) {
    if (!it->is_array())
      r.fail("init", "must be an array of {\"feature_report\": \"hex\"}");
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string path = "init[" + std::to_string(i) + "]";
      const json& item = (*it)[i];
      r.expect_object(item, path);
      r.allow_only(item, path, {"feature_report", "interface"});
      InitFeatureReport init;
      if (auto in = item.find("interface"); in != item.end()) {
        init.interface_number =
            static_cast<int>(r.integer_of(*in, Reader::join(path, "interface"), 0, 255));
      }
      const std::string hex_path = Reader::join(path, "feature_report");
      std::string hex = r.string_of(r.require(item, path, "feature_report"), hex_path);
      hex.erase(std::remove(hex.begin(), hex.end(), ' '), hex.end());
      if (hex.empty() || hex.size() % 2 != 0 ||
          hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
        r.fail(hex_path, "must be an even number of hex digits (spaces allowed)");
      }
      for (std::size_t b = 0; b < hex.size(); b += 2) {
        init.bytes.push_back(static_cast<std::uint8_t>(std::stoul(hex.substr(b, 2), nullptr, 16)));
      }
      p.init.push_back(std::move(init));
    }
  }

  // points
  const json& points = r.require(root, "", "points");
  r.expect_object(points, "points");
  r.allow_only(points, "points", {"hmd", "left", "right"});
  if (points.empty())
    r.fail("points", "must describe at least one of hmd, left, right");
  for (std::size_t i = 0; i < kPointCount; ++i) {
    auto it = points.find(kPointNames[i]);
    if (it == points.end())
      continue;
    const std::string path = "points." + std::string(kPointNames[i]);
    r.expect_object(*it, path);
    r.allow_only(*it, path, {"valid", "position", "orientation", "frame"});
    PointLayout& pt = p.points[i];
    pt.present = true;
    pt.frame = default_frame;
    if (auto f = it->find("frame"); f != it->end())
      pt.frame = parse_frame(r, *f, path + ".frame");
    if (auto v = it->find("valid"); v != it->end()) {
      const std::string vpath = path + ".valid";
      r.expect_object(*v, vpath);
      r.allow_only(*v, vpath, {"offset", "bit"});
      ValidBit vb;
      vb.offset = static_cast<std::size_t>(
          r.integer_of(r.require(*v, vpath, "offset"), vpath + ".offset", 0, 65535));
      vb.bit = static_cast<std::uint8_t>(
          r.integer_of(r.require(*v, vpath, "bit"), vpath + ".bit", 0, 7));
      check_fits(r, vpath + ".offset", vb.offset + 1, p.report_bytes);
      pt.valid = vb;
    }
    if (auto pos = it->find("position"); pos != it->end()) {
      const std::string ppath = path + ".position";
      r.expect_object(*pos, ppath);
      r.allow_only(*pos, ppath, {"offset", "type", "scale"});
      pt.has_position = true;
      pt.position = parse_run(r, *pos, ppath);
      check_fits(r, ppath + ".offset", pt.position.end(3), p.report_bytes);
    }
    if (auto o = it->find("orientation"); o != it->end()) {
      const std::string opath = path + ".orientation";
      pt.orientation = parse_orientation(r, *o, opath);
      const std::size_t n = pt.orientation.kind == OrientationKind::kQuaternion ? 4 : 3;
      check_fits(r, opath + ".offset", pt.orientation.field.end(n), p.report_bytes);
    }
    if (!pt.has_position && pt.orientation.kind == OrientationKind::kNone) {
      r.fail(path, "needs a position, an orientation or both");
    }
  }
  if (p.report_id != 0 && p.report_bytes < 2) {
    r.fail("report.size", "a numbered report needs its id byte and at least one data byte");
  }
  return p;
}

Profile load_profile_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw ProfileError(path.string(), "(file)", "cannot be opened for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_profile(text.str(), path.string());
}

std::vector<Profile> load_profile_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw ProfileError(dir.string(), "(directory)", "is not a directory");
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".json") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  std::vector<Profile> out;
  std::set<std::string> names;
  for (const auto& f : files) {
    Profile p = load_profile_file(f);
    if (!names.insert(p.name).second) {
      throw ProfileError(f.string(), "name",
                         "\"" + p.name + "\" is already used by another profile");
    }
    out.push_back(std::move(p));
  }
  return out;
}

bool matches(const DeviceMatch& match, const HidDeviceInfo& info) noexcept {
  if (match.vendor_id && *match.vendor_id != info.vendor_id)
    return false;
  if (match.product_id && *match.product_id != info.product_id)
    return false;
  if (match.usage_page && *match.usage_page != info.usage_page)
    return false;
  if (match.usage && *match.usage != info.usage)
    return false;
  if (match.interface_number && *match.interface_number != info.interface_number)
    return false;
  return true;
}

}  // namespace embody::hid_bridge
