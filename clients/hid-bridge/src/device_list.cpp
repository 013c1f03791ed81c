#include "embody/hid_bridge/device_list.h"

#include <hidapi.h>

#include <cstdio>
#include <sstream>

#include "embody/hid_bridge/hidapi_device.h"

namespace embody::hid_bridge {
namespace {

std::string hex4(unsigned v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", v & 0xFFFFu);
  return buf;
}

std::string describe_match(const DeviceMatch& m) {
  std::string s;
  auto add = [&](const std::string& part) { s += (s.empty() ? "" : ", ") + part; };
  if (m.vendor_id)
    add("vendor " + hex4(*m.vendor_id));
  if (m.product_id)
    add("product " + hex4(*m.product_id));
  if (m.usage_page)
    add("usage page " + hex4(*m.usage_page));
  if (m.usage)
    add("usage " + hex4(*m.usage));
  if (m.interface_number)
    add("interface " + std::to_string(*m.interface_number));
  return s;
}

}  // namespace

std::string format_device_list(const std::vector<HidDeviceInfo>& devices,
                               const std::vector<Profile>& profiles,
                               const std::string& profiles_dir, const std::string& hidapi_version) {
  std::ostringstream out;
  out << "Profiles (" << profiles.size() << ", from " << profiles_dir << "):\n";
  for (const Profile& p : profiles)
    out << "  " << p.name << "  [" << describe_match(p.match) << "]\n";
  out << "HID devices (hidapi " << hidapi_version << "): " << devices.size() << "\n";
  if (devices.empty()) {
    out << "  No HID devices found: hidapi enumerated no interfaces. Plug a tracker in; on Linux\n"
           "  each interface needs a /dev/hidraw* node the user can read (README.md,\n"
           "  \"Permissions\"). To run without hardware use --device PROFILE=RECORDING.hidrec.\n";
    return out.str();
  }
  std::size_t n = 0;
  for (const HidDeviceInfo& d : devices) {
    out << "  " << ++n << ". " << hex4(d.vendor_id) << ":" << hex4(d.product_id) << "  usage page "
        << hex4(d.usage_page) << " usage " << hex4(d.usage) << "  interface " << d.interface_number
        << "\n     path    " << d.path << "\n     serial  "
        << (d.serial.empty() ? "(none)" : d.serial) << "\n     name    "
        << (d.manufacturer.empty() ? "?" : d.manufacturer) << " / "
        << (d.product.empty() ? "?" : d.product) << "\n     profile ";
    std::string names;
    for (const Profile& p : profiles) {
      if (matches(p.match, d))
        names += (names.empty() ? "" : ", ") + p.name;
    }
    out << (names.empty() ? "(no profile matches)" : names) << "\n";
  }
  return out.str();
}

std::string list_devices(const std::vector<Profile>& profiles, const std::string& profiles_dir) {
  const hid_api_version* v = hid_version();
  const std::string version =
      std::to_string(v->major) + "." + std::to_string(v->minor) + "." + std::to_string(v->patch);
  return format_device_list(enumerate_hid_devices(), profiles, profiles_dir, version);
}

}  // namespace embody::hid_bridge
