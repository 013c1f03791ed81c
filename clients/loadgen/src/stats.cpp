#include "stats.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace embody::loadgen {

LatencyHistogram::LatencyHistogram(std::uint32_t bucket_us, std::size_t buckets)
    : bucket_us_(bucket_us == 0 ? 1 : bucket_us), counts_(buckets, 0) {}

void LatencyHistogram::add(std::int64_t latency_us) {
  latency_us = std::max<std::int64_t>(0, latency_us);
  const auto index = static_cast<std::size_t>(latency_us / bucket_us_);
  if (index < counts_.size()) {
    ++counts_[index];
  } else {
    ++overflow_;
  }
  ++count_;
  sum_us_ += latency_us;
  max_us_ = std::max(max_us_, latency_us);
}

void LatencyHistogram::merge(const LatencyHistogram& other) {
  const std::size_t n = std::min(counts_.size(), other.counts_.size());
  for (std::size_t i = 0; i < n; ++i)
    counts_[i] += other.counts_[i];
  overflow_ += other.overflow_;
  count_ += other.count_;
  sum_us_ += other.sum_us_;
  max_us_ = std::max(max_us_, other.max_us_);
}

double LatencyHistogram::mean_ms() const {
  return count_ == 0 ? 0.0 : static_cast<double>(sum_us_) / static_cast<double>(count_) / 1000.0;
}

double LatencyHistogram::percentile_ms(double p) const {
  if (count_ == 0)
    return 0.0;
  const auto rank =
      static_cast<std::uint64_t>(std::ceil(std::clamp(p, 0.0, 1.0) * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < counts_.size(); ++i) {
    seen += counts_[i];
    if (seen >= std::max<std::uint64_t>(rank, 1)) {
      const double upper_us = static_cast<double>((i + 1) * bucket_us_);
      return std::min(upper_us, static_cast<double>(max_us_)) / 1000.0;
    }
  }
  return max_ms();
}

ProcSample sample_process(int pid) {
  ProcSample s;
  const std::string base = pid == 0 ? "/proc/self" : "/proc/" + std::to_string(pid);
  std::ifstream stat(base + "/stat");
  std::string line;
  if (!std::getline(stat, line))
    return s;
  // Fields after the command (which may contain spaces) start after the last ')'.
  const std::size_t close = line.rfind(')');
  if (close == std::string::npos)
    return s;
  std::istringstream fields(line.substr(close + 2));
  std::string field;
  std::vector<std::string> values;
  while (fields >> field)
    values.push_back(field);
  // values[0] is field 3 (state); utime is field 14, stime field 15.
  if (values.size() < 13)
    return s;
  const double ticks = static_cast<double>(::sysconf(_SC_CLK_TCK));
  s.user_s = std::strtod(values[11].c_str(), nullptr) / ticks;
  s.sys_s = std::strtod(values[12].c_str(), nullptr) / ticks;
  s.cpu_s = s.user_s + s.sys_s;
  std::ifstream status(base + "/status");
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) {
      s.rss_mb = std::strtod(line.c_str() + 6, nullptr) / 1024.0;  // kB
      break;
    }
  }
  s.ok = true;
  return s;
}

std::map<std::string, double> parse_prometheus(std::string_view text) {
  std::map<std::string, double> out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos)
      end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    if (line.empty() || line.front() == '#')
      continue;
    // The value follows the last space outside the label braces.
    const std::size_t brace = line.rfind('}');
    const std::size_t space = line.find(' ', brace == std::string_view::npos ? 0 : brace);
    if (space == std::string_view::npos)
      continue;
    const std::string key(line.substr(0, space));
    const std::string value(line.substr(space + 1));
    char* parse_end = nullptr;
    const double v = std::strtod(value.c_str(), &parse_end);
    if (parse_end == value.c_str())
      continue;
    out[key] = v;
  }
  return out;
}

double metric_sum(const std::map<std::string, double>& metrics, std::string_view name) {
  double sum = 0.0;
  for (auto it = metrics.lower_bound(std::string(name)); it != metrics.end(); ++it) {
    const std::string_view key = it->first;
    if (!key.starts_with(name))
      break;
    if (key.size() == name.size() || key[name.size()] == '{')
      sum += it->second;
  }
  return sum;
}

double histogram_quantile(const std::map<std::string, double>& metrics, std::string_view name,
                          double q) {
  std::vector<std::pair<double, double>> buckets;  // (le, cumulative count)
  const std::string prefix = std::string(name) + "_bucket{";
  for (auto it = metrics.lower_bound(prefix); it != metrics.end(); ++it) {
    if (!it->first.starts_with(prefix))
      break;
    const std::size_t le = it->first.find("le=\"");
    if (le == std::string::npos)
      continue;
    const std::string bound = it->first.substr(le + 4, it->first.find('"', le + 4) - le - 4);
    const double upper = bound == "+Inf" ? INFINITY : std::strtod(bound.c_str(), nullptr);
    buckets.emplace_back(upper, it->second);
  }
  std::sort(buckets.begin(), buckets.end());
  if (buckets.empty() || buckets.back().second <= 0.0)
    return -1.0;
  const double rank = q * buckets.back().second;
  double lower = 0.0, below = 0.0;
  for (const auto& [upper, cumulative] : buckets) {
    if (cumulative >= rank) {
      if (std::isinf(upper))
        return lower;
      const double in_bucket = cumulative - below;
      const double f = in_bucket > 0.0 ? (rank - below) / in_bucket : 1.0;
      return lower + (upper - lower) * f;
    }
    lower = upper;
    below = cumulative;
  }
  return lower;
}

}  // namespace embody::loadgen
