#include "sim/metrics.h"

#include <cstdio>

namespace embody::server {
namespace {

void header(std::string& out, std::string_view name, std::string_view type, std::string_view help) {
  out.append("# HELP ").append(name).append(" ").append(help).append("\n");
  out.append("# TYPE ").append(name).append(" ").append(type).append("\n");
}

void number(std::string& out, double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  out.append(buf);
}

template <typename T>
void scalar(std::string& out, std::string_view name, std::string_view type, std::string_view help,
            const std::atomic<T>& v) {
  header(out, name, type, help);
  out.append(name).append(" ").append(std::to_string(v.load(std::memory_order_relaxed)));
  out.append("\n");
}

}  // namespace

void Histogram::observe(double seconds) {
  if (!(seconds >= 0.0))
    seconds = 0.0;
  for (std::size_t i = 0; i < kBuckets; ++i) {
    if (seconds <= kBoundsS[i]) {
      buckets_[i].fetch_add(1, std::memory_order_relaxed);
      break;
    }
  }
  count_.fetch_add(1, std::memory_order_relaxed);
  sum_ns_.fetch_add(static_cast<std::uint64_t>(seconds * 1e9), std::memory_order_relaxed);
}

void Histogram::render(std::string& out, std::string_view name, std::string_view help) const {
  header(out, name, "histogram", help);
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < kBuckets; ++i) {
    cumulative += buckets_[i].load(std::memory_order_relaxed);
    out.append(name).append("_bucket{le=\"");
    number(out, kBoundsS[i]);
    out.append("\"} ").append(std::to_string(cumulative)).append("\n");
  }
  const auto n = count_.load(std::memory_order_relaxed);
  out.append(name).append("_bucket{le=\"+Inf\"} ").append(std::to_string(n)).append("\n");
  out.append(name).append("_sum ");
  number(out, static_cast<double>(sum_ns_.load(std::memory_order_relaxed)) * 1e-9);
  out.append("\n");
  out.append(name).append("_count ").append(std::to_string(n)).append("\n");
}

void LabeledCounter::add(std::string_view label, std::uint64_t n) {
  std::lock_guard lock(mutex_);
  auto it = values_.find(label);
  if (it == values_.end()) {
    values_.emplace(std::string(label), n);
  } else {
    it->second += n;
  }
}

std::uint64_t LabeledCounter::get(std::string_view label) const {
  std::lock_guard lock(mutex_);
  auto it = values_.find(label);
  return it == values_.end() ? 0 : it->second;
}

void LabeledCounter::render(std::string& out, std::string_view name, std::string_view label_name,
                            std::string_view help) const {
  header(out, name, "counter", help);
  std::lock_guard lock(mutex_);
  for (const auto& [label, value] : values_) {
    out.append(name).append("{").append(label_name).append("=\"").append(label).append("\"} ");
    out.append(std::to_string(value)).append("\n");
  }
}

std::string Metrics::render_prometheus() const {
  std::string out;
  out.reserve(6000);
  scalar(out, "embody_connections", "gauge", "Open WebSocket sessions.", connections);
  scalar(out, "embody_connections_total", "counter", "WebSocket sessions accepted.",
         connections_total);
  scalar(
      out, "embody_pending_connections", "gauge",
      "Accepted TCP connections that have not joined a room yet (HTTP, upgrade or join pending).",
      pending_connections);
  scalar(out, "embody_rooms", "gauge", "Rooms with at least one avatar.", rooms);
  scalar(out, "embody_avatars", "gauge", "Avatars in all rooms, bots included.", avatars);
  scalar(out, "embody_ticks_total", "counter", "Simulation ticks run.", ticks);
  scalar(out, "embody_tick_overruns_total", "counter",
         "Ticks whose work took longer than one tick period.", tick_overruns);
  scalar(out, "embody_ticks_skipped_total", "counter",
         "Tick slots skipped to stay on the fixed grid after an overrun.", ticks_skipped);
  tick_duration.render(out, "embody_tick_duration_seconds",
                       "Work per tick: solve, encode and hand-off to sessions.");
  tick_jitter.render(out, "embody_tick_jitter_seconds",
                     "Distance of each tick's start from its scheduled time.");
  solve_duration.render(out, "embody_solve_duration_seconds",
                        "Solve, encode and hand-off of every room, per tick.");
  scalar(out, "embody_frames_sent_total", "counter", "Body frames written to sockets.",
         frames_sent);
  scalar(out, "embody_frames_dropped_total", "counter",
         "Unsent body frames replaced by a newer one (slow readers).", frames_dropped);
  scalar(out, "embody_bytes_in_total", "counter", "WebSocket payload bytes received.", bytes_in);
  scalar(out, "embody_bytes_out_total", "counter", "WebSocket payload bytes sent.", bytes_out);
  scalar(out, "embody_messages_in_total", "counter", "WebSocket messages received.", messages_in);
  scalar(out, "embody_poses_accepted_total", "counter", "Poses that passed validation.",
         poses_accepted);
  poses_rejected.render(out, "embody_poses_rejected_total", "reason",
                        "Poses rejected before the solver, by reason.");
  controls_rejected.render(out, "embody_control_messages_rejected_total", "reason",
                           "Control (text) messages refused or dropped, by reason.");
  closes.render(out, "embody_closes_total", "code", "WebSocket sessions closed, by close code.");
  handshakes_refused.render(out, "embody_handshakes_refused_total", "reason",
                            "WebSocket upgrades refused at the handshake, by reason.");
  scalar(out, "embody_http_requests_total", "counter", "Plain HTTP requests served.",
         http_requests);
  http_refused.render(out, "embody_http_refused_total", "reason",
                      "Plain HTTP requests refused, by reason.");
  return out;
}

}  // namespace embody::server
