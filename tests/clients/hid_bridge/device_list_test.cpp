// What --list prints, with and without devices.
#include "embody/hid_bridge/device_list.h"

#include <gtest/gtest.h>

#include "hid_bridge_test_util.h"

namespace embody::hid_bridge {
namespace {

TEST(DeviceList, SaysClearlyWhenThereAreNoDevices) {
  const auto profiles = load_profile_dir(EMBODY_HID_PROFILES_DIR);
  const std::string text = format_device_list({}, profiles, "profiles", "0.13.1");
  EXPECT_NE(text.find("HID devices (hidapi 0.13.1): 0\n  No HID devices found"), std::string::npos)
      << text;
  EXPECT_NE(text.find("razer-hydra  [vendor 1532, product 0300, interface 0]"), std::string::npos);
}

TEST(DeviceList, ShowsEachInterfaceWithItsMatchingProfile) {
  const auto profiles = load_profile_dir(EMBODY_HID_PROFILES_DIR);
  HidDeviceInfo hydra;
  hydra.path = "/dev/hidraw3";
  hydra.vendor_id = 0x1532;
  hydra.product_id = 0x0300;
  hydra.interface_number = 0;
  hydra.serial = "ABC";
  hydra.product = "Razer Hydra";
  HidDeviceInfo diy;
  diy.path = "/dev/hidraw4";
  diy.vendor_id = 0x1209;
  diy.product_id = 0x0001;
  diy.usage_page = 0xFF45;
  diy.usage = 0x0001;
  HidDeviceInfo mouse;
  mouse.path = "/dev/hidraw0";
  mouse.usage_page = 0x0001;
  mouse.usage = 0x0002;
  const std::string text = format_device_list({hydra, diy, mouse}, profiles, "p", "0.13.1");
  EXPECT_NE(text.find("1. 1532:0300  usage page 0000 usage 0000  interface 0\n"
                      "     path    /dev/hidraw3\n"
                      "     serial  ABC\n"
                      "     name    ? / Razer Hydra\n"
                      "     profile razer-hydra\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("/dev/hidraw4\n     serial  (none)\n     name    ? / ?\n     profile "
                      "embody-diy-3point\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("profile (no profile matches)"), std::string::npos) << text;
}

}  // namespace
}  // namespace embody::hid_bridge
