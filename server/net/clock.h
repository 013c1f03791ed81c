// The two clocks the sessions read: monotonic seconds (pose timing, PoseGuard) and Unix seconds
// (token expiry).
#pragma once

#include <chrono>
#include <cstdint>

namespace embody::server {

/// Seconds on the steady clock (arbitrary epoch): for intervals only.
inline double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Seconds since the Unix epoch (wall clock): token expiry.
inline std::int64_t unix_now_s() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace embody::server
