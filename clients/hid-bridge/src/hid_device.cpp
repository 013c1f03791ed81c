#include "embody/hid_bridge/hid_device.h"

#include <chrono>
#include <thread>

namespace embody::hid_bridge {

double SteadyClock::now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void SteadyClock::sleep_for(double dt_s) {
  if (dt_s > 0.0)
    std::this_thread::sleep_for(std::chrono::duration<double>(dt_s));
}

std::string_view to_string(ReadStatus status) noexcept {
  switch (status) {
    case ReadStatus::kReport:
      return "report";
    case ReadStatus::kTimeout:
      return "timeout";
    case ReadStatus::kDisconnected:
      return "disconnected";
  }
  return "?";
}

}  // namespace embody::hid_bridge
