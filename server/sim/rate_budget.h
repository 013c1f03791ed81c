// A token bucket with a flood detector, for one connection's messages of one kind. The server
// keeps two per connection, so that one kind of traffic cannot spend the other's budget: poses
// (PoseGuard; proto::kMaxPoseRateHz, proto::kPoseBurst) and control messages (join, calibrate,
// leave, ping and undecodable text; proto::kMaxControlRateHz, proto::kControlBurst).
// No allocation, no exceptions; time is passed in (seconds, any monotonic origin) so tests are
// deterministic.
#pragma once

namespace embody::server {

struct RateBudgetLimits {
  double rate_hz = 120.0;     ///< sustained messages per second; the bucket refills at this
  double burst = 30.0;        ///< bucket depth: messages admitted at once after a pause
  double close_factor = 3.0;  ///< more than close_factor × rate_hz drops within 1 s: close
};

enum class RateVerdict : unsigned char {
  kAdmitted = 0,
  kDropped,  ///< above the budget: drop the message, tell the client (rate_limited)
  kClose,    ///< a flood far above the budget: close with proto::CloseCode::kRateLimited (4100)
};

class RateBudget {
 public:
  explicit RateBudget(const RateBudgetLimits& limits = {});

  /// Spends one token for a message arriving at `now_s`.
  RateVerdict admit(double now_s);

 private:
  RateBudgetLimits limits_;
  double tokens_;
  double last_refill_s_ = -1.0;
  double window_start_s_ = 0.0;
  int window_drops_ = 0;
};

}  // namespace embody::server
