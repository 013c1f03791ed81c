// Process-wide counters, gauges and histograms, rendered in the Prometheus text format (0.0.4).
// Updated from the tick thread and the network threads with relaxed atomics; rare, keyed counters
// (rejections by reason, closes by code) take a mutex.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

namespace embody::server {

/// A fixed-bucket histogram of durations in seconds (cumulative buckets as Prometheus expects).
class Histogram {
 public:
  static constexpr std::size_t kBuckets = 14;
  /// Upper bounds in seconds, from 50 µs to 100 ms.
  static constexpr std::array<double, kBuckets> kBoundsS = {
      0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.002, 0.004,
      0.008,   0.012,  0.01667, 0.025,  0.033, 0.05,  0.1};

  void observe(double seconds);
  void render(std::string& out, std::string_view name, std::string_view help) const;
  std::uint64_t count() const { return count_.load(std::memory_order_relaxed); }

 private:
  std::array<std::atomic<std::uint64_t>, kBuckets> buckets_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint64_t> sum_ns_{0};
};

/// A counter keyed by a short label value (`reason="nan"`, `code="1009"`).
class LabeledCounter {
 public:
  void add(std::string_view label, std::uint64_t n = 1);
  std::uint64_t get(std::string_view label) const;
  void render(std::string& out, std::string_view name, std::string_view label_name,
              std::string_view help) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t, std::less<>> values_;
};

struct Metrics {
  using Counter = std::atomic<std::uint64_t>;
  using Gauge = std::atomic<std::int64_t>;

  Gauge connections{0};          ///< open WebSocket sessions (joined or not)
  Gauge pending_connections{0};  ///< accepted TCP connections not yet joined (HTTP, upgrade, join)
  Gauge rooms{0};                ///< rooms with at least one avatar
  Gauge avatars{0};              ///< avatars in all rooms (clients and bots)
  Counter connections_total{0};
  Counter ticks{0};
  Counter tick_overruns{0};   ///< ticks whose work took longer than the tick period
  Counter ticks_skipped{0};   ///< tick slots skipped after an overrun to stay on the grid
  Histogram tick_duration;    ///< work per tick (solve + encode + hand-off)
  Histogram tick_jitter;      ///< |actual start - scheduled start|
  Histogram solve_duration;   ///< solver time per tick, all avatars
  Counter frames_sent{0};     ///< frames written to a socket
  Counter frames_dropped{0};  ///< unsent frames replaced by a newer one
  Counter bytes_in{0};
  Counter bytes_out{0};
  Counter messages_in{0};
  Counter poses_accepted{0};
  LabeledCounter poses_rejected;      ///< reason
  LabeledCounter controls_rejected;   ///< reason: control (text) messages refused or dropped
  LabeledCounter closes;              ///< code sent or received
  LabeledCounter handshakes_refused;  ///< reason
  Counter http_requests{0};
  LabeledCounter http_refused;  ///< reason: plain HTTP requests refused (auth, outside web root)

  /// The whole exposition, `# HELP` / `# TYPE` included.
  std::string render_prometheus() const;
};

}  // namespace embody::server
