// Device profiles: where a tracked point's pose sits in a HID input report and how to turn it into
// the protocol's axes and units (docs/conventions.md). Profiles are JSON files (README.md, "Profile
// format"); loading happens at start-up and throws ProfileError naming the file, the field and the
// reason. Decoding a report (report_decoder.h) never throws.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace embody::hid_bridge {

// The tracked points of the protocol, in validity-bit order (conventions.md: hmd, left, right).
inline constexpr std::size_t kPointCount = 3;
inline constexpr std::array<std::string_view, kPointCount> kPointNames = {"hmd", "left", "right"};

// Scalar types a report field may use. Integers are two's complement.
enum class ScalarType : std::uint8_t { kU8, kI8, kU16, kI16, kU32, kI32, kF32, kF64 };
std::size_t size_of(ScalarType type) noexcept;
std::string_view to_string(ScalarType type) noexcept;

enum class Endian : std::uint8_t { kLittle, kBig };

// A run of `count` equal scalars starting at byte `offset` of the report (offset 0 is the first
// byte hid_read returns, i.e. the report id when the device numbers its reports). Each decoded
// value is raw * scale.
struct FieldRun {
  std::size_t offset = 0;
  ScalarType type = ScalarType::kF32;
  double scale = 1.0;
  std::size_t end(std::size_t count) const noexcept { return offset + count * size_of(type); }
};

// How the device's axes relate to the protocol's (right-handed, +X right, +Y up, -Z forward).
// protocol axis i = sign[i] * device axis source[i]. determinant() is +1 for a right-handed device
// frame and -1 for a left-handed one (one or three axes flipped); orientations are converted
// accordingly (report_decoder.h).
struct AxisMap {
  std::array<std::uint8_t, 3> source{0, 1, 2};
  std::array<std::int8_t, 3> sign{1, 1, 1};
  int determinant() const noexcept;
};

enum class OrientationKind : std::uint8_t { kNone, kQuaternion, kEuler };

struct OrientationLayout {
  OrientationKind kind = OrientationKind::kNone;  // kNone: identity orientation
  FieldRun field;  // 4 components (quaternion) or 3 angles (Euler), after scale: unit / radians
  // Quaternion: storage index of x, y, z and w (order "wxyz" gives {1, 2, 3, 0}).
  std::array<std::uint8_t, 4> quat_index{0, 1, 2, 3};
  // Euler: the device axis (0 x, 1 y, 2 z) of each stored angle, in storage order; the rotation is
  // R(axis0, a0) * R(axis1, a1) * R(axis2, a2) (intrinsic: axis0 first). "yxz" is yaw-pitch-roll.
  std::array<std::uint8_t, 3> euler_axes{1, 0, 2};
};

// An optional bit in the report that says whether the point is tracked.
struct ValidBit {
  std::size_t offset = 0;
  std::uint8_t bit = 0;  // 0..7
};

struct PointLayout {
  bool present = false;           // the profile provides this point
  std::optional<ValidBit> valid;  // absent: valid whenever a report arrives
  bool has_position = false;
  FieldRun position;  // 3 components, metres after scale, in the device's axes
  OrientationLayout orientation;
  AxisMap frame;  // device axes -> protocol axes
};

// Which enumerated HID interfaces the profile applies to. Every given field must match.
struct DeviceMatch {
  std::optional<std::uint16_t> vendor_id;
  std::optional<std::uint16_t> product_id;
  std::optional<std::uint16_t> usage_page;
  std::optional<std::uint16_t> usage;
  std::optional<int> interface_number;
};

// A feature report sent after the device is opened (e.g. to switch a device into its tracking
// mode). bytes[0] is the report id (0 for unnumbered reports), as hid_send_feature_report wants.
struct InitFeatureReport {
  std::optional<int> interface_number;  // absent: the opened interface
  std::vector<std::uint8_t> bytes;
};

struct Profile {
  std::string name;  // identifier, used in --list, calibration files and logs
  std::string description;
  std::string source;  // the file it came from (for messages)
  DeviceMatch match;
  std::uint8_t report_id = 0;    // 0: the device does not number its reports
  std::size_t report_bytes = 0;  // shorter reports are rejected
  Endian endian = Endian::kLittle;
  double timeout_s = 0.25;  // a point is invalid after this long without a valid sample
  std::vector<InitFeatureReport> init;
  std::array<PointLayout, kPointCount> points{};
};

// Thrown while loading profiles (start-up only). what() reads "file: field: reason".
class ProfileError : public std::runtime_error {
 public:
  ProfileError(std::string file, std::string field, std::string reason);
  const std::string& file() const noexcept { return file_; }
  const std::string& field() const noexcept { return field_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string file_, field_, reason_;
};

// Parses one profile. `source` names it in errors (a file path or "<test>").
Profile parse_profile(std::string_view json_text, std::string_view source);
Profile load_profile_file(const std::filesystem::path& path);
// Every *.json in `dir`, sorted by file name. Throws on the first bad one; duplicate names throw.
std::vector<Profile> load_profile_dir(const std::filesystem::path& dir);

// What hidapi tells about one interface (also filled by tests).
struct HidDeviceInfo {
  std::string path;
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::uint16_t usage_page = 0;
  std::uint16_t usage = 0;
  int interface_number = -1;
  std::string serial;
  std::string manufacturer;
  std::string product;
};

bool matches(const DeviceMatch& match, const HidDeviceInfo& info) noexcept;

}  // namespace embody::hid_bridge
