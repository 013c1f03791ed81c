#include "sim/rate_budget.h"

#include <algorithm>

namespace embody::server {

RateBudget::RateBudget(const RateBudgetLimits& limits) : limits_(limits), tokens_(limits.burst) {}

RateVerdict RateBudget::admit(double now_s) {
  if (last_refill_s_ < 0.0)
    last_refill_s_ = now_s;
  const double elapsed = std::max(0.0, now_s - last_refill_s_);
  tokens_ = std::min(limits_.burst, tokens_ + elapsed * limits_.rate_hz);
  last_refill_s_ = now_s;
  if (now_s - window_start_s_ >= 1.0) {
    window_start_s_ = now_s;
    window_drops_ = 0;
  }
  if (tokens_ >= 1.0) {
    tokens_ -= 1.0;
    return RateVerdict::kAdmitted;
  }
  ++window_drops_;
  return window_drops_ > static_cast<int>(limits_.close_factor * limits_.rate_hz)
             ? RateVerdict::kClose
             : RateVerdict::kDropped;
}

}  // namespace embody::server
