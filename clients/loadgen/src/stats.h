// Measurement helpers of embody-loadgen: latency histograms, /proc sampling and the Prometheus
// text the server's /metrics returns. No networking here (testable on its own).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace embody::loadgen {

// Fixed-width buckets from 0 to bucket_us · buckets; larger values land in an overflow bucket.
// The exact maximum is kept; percentiles are the upper edge of the bucket holding the rank.
class LatencyHistogram {
 public:
  LatencyHistogram(std::uint32_t bucket_us, std::size_t buckets);
  void add(std::int64_t latency_us);
  void merge(const LatencyHistogram& other);  // same geometry
  std::uint64_t count() const { return count_; }
  double mean_ms() const;
  double max_ms() const { return static_cast<double>(max_us_) / 1000.0; }
  // p in [0, 1]; 0 when empty. Overflowed ranks report the maximum.
  double percentile_ms(double p) const;

 private:
  std::uint32_t bucket_us_;
  std::vector<std::uint32_t> counts_;
  std::uint64_t overflow_ = 0;
  std::uint64_t count_ = 0;
  std::int64_t sum_us_ = 0;
  std::int64_t max_us_ = 0;
};

// CPU time in seconds (user, kernel and their sum; the kernel's 10 ms clock ticks, so figures
// are meaningful over seconds) and resident memory of a process, from /proc/<pid>/stat and
// /proc/<pid>/status. ok = false when the process is gone or /proc is unreadable.
struct ProcSample {
  bool ok = false;
  double user_s = 0.0;
  double sys_s = 0.0;
  double cpu_s = 0.0;  // user_s + sys_s
  double rss_mb = 0.0;
};
ProcSample sample_process(int pid);  // 0: this process

// Prometheus text format 0.0.4: one entry per sample line, keyed by the metric name plus its
// label set exactly as written (`embody_closes_total{code="4101"}`). Comments are skipped.
std::map<std::string, double> parse_prometheus(std::string_view text);
// Sum over every sample of a metric name (all label sets), 0 when absent.
double metric_sum(const std::map<std::string, double>& metrics, std::string_view name);
// Quantile q of a Prometheus histogram (`name_bucket{le=...}` cumulative counts), by linear
// interpolation inside the bucket; -1 when absent or empty.
double histogram_quantile(const std::map<std::string, double>& metrics, std::string_view name,
                          double q);

}  // namespace embody::loadgen
