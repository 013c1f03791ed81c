#include "embody/client/backoff.h"

#include <algorithm>
#include <cmath>

namespace embody::client {

Backoff::Backoff(const BackoffOptions& options, std::uint64_t seed)
    : options_(options), state_(seed == 0 ? 0x9E3779B97F4A7C15ull : seed) {}

std::chrono::milliseconds Backoff::next() {
  const double initial = static_cast<double>(options_.initial.count());
  const double cap = static_cast<double>(options_.max.count());
  const double factor = std::max(1.0, options_.factor);
  const double base = std::min(cap, initial * std::pow(factor, static_cast<double>(attempt_)));
  if (attempt_ < 64)
    ++attempt_;
  // xorshift64*: cheap, deterministic per seed, good enough for jitter.
  state_ ^= state_ >> 12;
  state_ ^= state_ << 25;
  state_ ^= state_ >> 27;
  const std::uint64_t r = state_ * 0x2545F4914F6CDD1Dull;
  const double unit = static_cast<double>(r >> 11) * (1.0 / 9007199254740992.0);  // [0, 1)
  const double jitter = std::clamp(options_.jitter, 0.0, 0.999);
  const double delay = base * (1.0 - jitter * unit);
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::llround(delay)));
}

}  // namespace embody::client
