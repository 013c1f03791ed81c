#include "stats.h"

#include <gtest/gtest.h>

namespace embody::loadgen {
namespace {

TEST(LatencyHistogram, PercentilesAreBucketUpperEdgesCappedByTheMax) {
  LatencyHistogram h(100, 100);  // 100 µs buckets to 10 ms
  for (int i = 1; i <= 100; ++i)
    h.add(i * 50);  // 50 µs .. 5 ms
  EXPECT_EQ(h.count(), 100u);
  EXPECT_NEAR(h.percentile_ms(0.5), 2.5, 0.1001);
  EXPECT_NEAR(h.percentile_ms(0.99), 5.0, 0.1001);
  EXPECT_DOUBLE_EQ(h.max_ms(), 5.0);
  EXPECT_NEAR(h.mean_ms(), 2.525, 1e-9);
}

TEST(LatencyHistogram, OverflowReportsTheMaximum) {
  LatencyHistogram h(10, 10);  // to 100 µs
  h.add(50);
  h.add(5000);
  EXPECT_DOUBLE_EQ(h.percentile_ms(1.0), 5.0);
  LatencyHistogram empty(10, 10);
  EXPECT_EQ(empty.percentile_ms(0.99), 0.0);
}

TEST(LatencyHistogram, MergeAddsCounts) {
  LatencyHistogram a(10, 100), b(10, 100);
  a.add(100);
  b.add(900);
  a.merge(b);
  EXPECT_EQ(a.count(), 2u);
  EXPECT_DOUBLE_EQ(a.max_ms(), 0.9);
}

TEST(Prometheus, ParsesSamplesWithAndWithoutLabels) {
  const auto m = parse_prometheus(
      "# HELP embody_ticks_total Ticks.\n"
      "# TYPE embody_ticks_total counter\n"
      "embody_ticks_total 600\n"
      "embody_closes_total{code=\"4101\"} 3\n"
      "embody_closes_total{code=\"1000\"} 7\n"
      "embody_tick_duration_seconds_bucket{le=\"0.001\"} 50\n"
      "embody_tick_duration_seconds_bucket{le=\"0.002\"} 90\n"
      "embody_tick_duration_seconds_bucket{le=\"+Inf\"} 100\n");
  EXPECT_EQ(m.at("embody_ticks_total"), 600);
  EXPECT_EQ(metric_sum(m, "embody_closes_total"), 10);
  EXPECT_EQ(metric_sum(m, "embody_ticks"), 0);  // a prefix is not a metric
  EXPECT_NEAR(histogram_quantile(m, "embody_tick_duration_seconds", 0.5), 0.001, 1e-12);
  EXPECT_NEAR(histogram_quantile(m, "embody_tick_duration_seconds", 0.7), 0.0015, 1e-12);
  EXPECT_NEAR(histogram_quantile(m, "embody_tick_duration_seconds", 0.95), 0.002, 1e-12);
  EXPECT_EQ(histogram_quantile(m, "embody_missing_seconds", 0.5), -1.0);
}

TEST(ProcSample, ReadsThisProcess) {
  const ProcSample s = sample_process(0);
  EXPECT_TRUE(s.ok);
  EXPECT_GT(s.rss_mb, 0.0);
  EXPECT_GE(s.cpu_s, 0.0);
  EXPECT_FALSE(sample_process(999999999).ok);
}

}  // namespace
}  // namespace embody::loadgen
