// The hidapi implementation (Debian's libhidapi-dev 0.13, hidraw backend on Linux).
#pragma once

#include <memory>
#include <vector>

#include "embody/hid_bridge/hid_device.h"

namespace embody::hid_bridge {

// Calls hid_init once and hid_exit at destruction; keep one alive while using hidapi.
class HidapiLibrary {
 public:
  HidapiLibrary();
  ~HidapiLibrary();
  HidapiLibrary(const HidapiLibrary&) = delete;
  HidapiLibrary& operator=(const HidapiLibrary&) = delete;
  bool ok() const noexcept { return ok_; }

 private:
  bool ok_ = false;
};

// Every HID interface hidapi can see (hid_enumerate(0, 0)), in enumeration order.
std::vector<HidDeviceInfo> enumerate_hid_devices();

class HidapiOpener final : public DeviceOpener {
 public:
  std::unique_ptr<HidDevice> open(const Profile& profile) noexcept override;
};

}  // namespace embody::hid_bridge
