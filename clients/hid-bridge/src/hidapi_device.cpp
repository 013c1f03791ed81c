#include "embody/hid_bridge/hidapi_device.h"

#include <hidapi.h>

#include <cmath>
#include <cstdio>

namespace embody::hid_bridge {
namespace {

std::string narrow(const wchar_t* w) {
  if (w == nullptr)
    return {};
  std::string out;
  for (; *w != 0; ++w) {
    // Serials and names are ASCII in practice; anything else is shown as '?'.
    out.push_back(*w > 0 && *w < 128 ? static_cast<char>(*w) : '?');
  }
  return out;
}

class HidapiDevice final : public HidDevice {
 public:
  HidapiDevice(hid_device* handle, std::string path) : handle_(handle), path_(std::move(path)) {}
  ~HidapiDevice() override { close(); }

  ReadResult read(std::span<std::uint8_t> buffer, double timeout_s) noexcept override {
    if (handle_ == nullptr)
      return {ReadStatus::kDisconnected, 0};
    const int ms = static_cast<int>(std::lround(std::max(0.0, timeout_s) * 1000.0));
    const int n = hid_read_timeout(handle_, buffer.data(), buffer.size(), ms);
    if (n < 0)
      return {ReadStatus::kDisconnected, 0};  // hidraw: ENODEV after an unplug
    if (n == 0)
      return {ReadStatus::kTimeout, 0};
    return {ReadStatus::kReport, static_cast<std::size_t>(n)};
  }

  void close() noexcept override {
    if (handle_ != nullptr)
      hid_close(handle_);
    handle_ = nullptr;
  }

  std::string describe() const override { return path_; }

 private:
  hid_device* handle_;
  std::string path_;
};

HidDeviceInfo to_info(const hid_device_info* d) {
  HidDeviceInfo info;
  info.path = d->path != nullptr ? d->path : "";
  info.vendor_id = d->vendor_id;
  info.product_id = d->product_id;
  info.usage_page = d->usage_page;
  info.usage = d->usage;
  info.interface_number = d->interface_number;
  info.serial = narrow(d->serial_number);
  info.manufacturer = narrow(d->manufacturer_string);
  info.product = narrow(d->product_string);
  return info;
}

}  // namespace

HidapiLibrary::HidapiLibrary() : ok_(hid_init() == 0) {}
HidapiLibrary::~HidapiLibrary() {
  if (ok_)
    hid_exit();
}

std::vector<HidDeviceInfo> enumerate_hid_devices() {
  std::vector<HidDeviceInfo> out;
  hid_device_info* list = hid_enumerate(0, 0);
  for (const hid_device_info* d = list; d != nullptr; d = d->next)
    out.push_back(to_info(d));
  hid_free_enumeration(list);
  return out;
}

std::unique_ptr<HidDevice> HidapiOpener::open(const Profile& profile) noexcept {
  try {
    const std::vector<HidDeviceInfo> devices = enumerate_hid_devices();
    for (const HidDeviceInfo& info : devices) {
      if (!matches(profile.match, info))
        continue;
      hid_device* handle = hid_open_path(info.path.c_str());
      if (handle == nullptr)
        continue;  // e.g. no permission; --list shows the path
      // Init feature reports go to the opened interface or to a sibling interface of the same
      // physical device (same vendor/product/serial), e.g. the Razer Hydra's control interface.
      for (const InitFeatureReport& init : profile.init) {
        hid_device* target = handle;
        hid_device* sibling = nullptr;
        if (init.interface_number && *init.interface_number != info.interface_number) {
          for (const HidDeviceInfo& other : devices) {
            if (other.vendor_id == info.vendor_id && other.product_id == info.product_id &&
                other.serial == info.serial && other.interface_number == *init.interface_number) {
              sibling = hid_open_path(other.path.c_str());
              break;
            }
          }
          target = sibling;
        }
        if (target != nullptr) {
          if (hid_send_feature_report(target, init.bytes.data(), init.bytes.size()) < 0) {
            std::fprintf(stderr, "hid-bridge: %s: init feature report failed\n", info.path.c_str());
          }
        }
        if (sibling != nullptr)
          hid_close(sibling);
      }
      return std::make_unique<HidapiDevice>(handle, info.path);
    }
  } catch (...) {
    // Allocation failure while enumerating: treat as "not present now".
  }
  return nullptr;
}

}  // namespace embody::hid_bridge
