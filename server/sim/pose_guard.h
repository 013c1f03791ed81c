// Everything a pose must pass before it reaches the solver, per connection: the pose rate budget
// (a token bucket of its own: control messages have theirs, rate_budget.h), the proto decoder's
// checks (size, version, NaN/±Inf, non-unit quaternions, range), the solver's own validate() (HMD
// height), and impossible jumps between consecutive accepted poses. Rejections are counted by
// reason; a connection that keeps sending bad input is told to close. No allocation, no exceptions;
// time is passed in so tests are deterministic.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "embody/proto/messages.h"
#include "sim/rate_budget.h"

namespace embody::server {

enum class PoseVerdict : std::uint8_t {
  kAccepted = 0,
  kRejected,          // dropped and counted; the connection stays
  kCloseInvalid,      // invalid poses persisted: close with proto::CloseCode::kInvalidInput (4007)
  kCloseRateLimited,  // rate far above the limit persisted: close with kRateLimited (4100)
};

struct PoseGuardLimits {
  double rate_hz = 120.0;             // sustained poses per second (proto::kMaxPoseRateHz)
  double burst = 30.0;                // bucket depth (proto::kPoseBurst)
  double max_speed_mps = 12.0;        // faster device motion between accepted poses is a jump
  double jump_slack_m = 0.25;         // displacement always allowed (tracking noise, re-centring)
  int max_consecutive_invalid = 120;  // invalid poses in a row before kCloseInvalid
  double rate_close_factor = 3.0;     // > factor × rate_hz drops within 1 s → kCloseRateLimited
};

struct PoseCheck {
  PoseVerdict verdict = PoseVerdict::kRejected;
  std::string_view reason;  // stable metric label when rejected ("nan", "jump", "rate_limited"...)
};

class PoseGuard {
 public:
  explicit PoseGuard(const PoseGuardLimits& limits = {});

  /// The pose rate budget (binary and JSON poses only; control messages have their own).
  RateVerdict admit_pose(double now_s) { return rate_.admit(now_s); }

  /// Decodes and checks a binary pose (proto wire format). `out` is valid when accepted.
  PoseCheck check_binary(std::span<const std::uint8_t> bytes, double now_s,
                         proto::PoseMessage& out);
  /// Checks an already decoded pose (the JSON form decodes in proto; the same checks follow).
  PoseCheck check_decoded(const proto::PoseMessage& pose, double now_s);
  /// For a pose the proto decoder refused: counts toward persistence, gives the reason label.
  PoseCheck reject_decode(proto::DecodeError error);

 private:
  PoseCheck reject(std::string_view reason);

  PoseGuardLimits limits_;
  RateBudget rate_;
  int consecutive_invalid_ = 0;
  bool have_last_ = false;
  double last_accept_s_ = 0.0;
  proto::PoseMessage last_{};
};

/// The metric label for a proto decode error ("truncated", "not_finite", ...).
std::string_view reject_reason(proto::DecodeError error);

}  // namespace embody::server
