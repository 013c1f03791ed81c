// Exponential reconnect backoff with jitter: delay(n) = min(max, initial · factor^n), then scaled
// by a uniform factor in [1 − jitter, 1] so that many clients cut off at once do not return in
// lock step. reset() after a successful join.
#pragma once

#include <chrono>
#include <cstdint>

namespace embody::client {

struct BackoffOptions {
  std::chrono::milliseconds initial{250};  // first retry delay
  std::chrono::milliseconds max{10000};    // cap
  double factor = 2.0;                     // growth per failed attempt, >= 1
  double jitter = 0.2;                     // [0, 1): share of the delay that is randomised
};

class Backoff {
 public:
  explicit Backoff(const BackoffOptions& options = {}, std::uint64_t seed = 1);
  // The delay before the next attempt; each call counts one more failed attempt.
  std::chrono::milliseconds next();
  void reset() { attempt_ = 0; }
  int attempt() const { return attempt_; }

 private:
  BackoffOptions options_;
  int attempt_ = 0;
  std::uint64_t state_;
};

}  // namespace embody::client
