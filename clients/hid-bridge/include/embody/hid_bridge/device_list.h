// `embody-hid-bridge --list`: every HID interface hidapi sees, with the profiles that match it.
#pragma once

#include <string>
#include <vector>

#include "embody/hid_bridge/profile.h"

namespace embody::hid_bridge {

// The text --list prints. Pure (devices are passed in) so tests can check it.
std::string format_device_list(const std::vector<HidDeviceInfo>& devices,
                               const std::vector<Profile>& profiles,
                               const std::string& profiles_dir, const std::string& hidapi_version);

// hid_enumerate + format_device_list.
std::string list_devices(const std::vector<Profile>& profiles, const std::string& profiles_dir);

}  // namespace embody::hid_bridge
