// One-line structured logs (logfmt: `ts=... level=info event=listening port=8080`), one write per
// line so lines from different threads never interleave. Cheap when the level is disabled.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace embody::server {

enum class LogLevel : int { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

/// Parses "debug", "info", "warn" or "error"; returns false for anything else.
bool parse_log_level(std::string_view text, LogLevel& out);
void set_log_level(LogLevel level);
bool log_enabled(LogLevel level);

/// Builds one log line and writes it to stderr when destroyed.
/// `Log(LogLevel::kInfo, "listening").kv("port", 8080);`
class Log {
 public:
  Log(LogLevel level, std::string_view event);
  ~Log();
  Log(const Log&) = delete;
  Log& operator=(const Log&) = delete;

  Log& kv(std::string_view key, std::string_view value);
  Log& kv(std::string_view key, const char* value) { return kv(key, std::string_view(value)); }
  Log& kv(std::string_view key, const std::string& value) {
    return kv(key, std::string_view(value));
  }
  Log& kv(std::string_view key, std::int64_t value);
  Log& kv(std::string_view key, std::uint64_t value);
  Log& kv(std::string_view key, int value) { return kv(key, static_cast<std::int64_t>(value)); }
  Log& kv(std::string_view key, unsigned value) {
    return kv(key, static_cast<std::uint64_t>(value));
  }
  Log& kv(std::string_view key, double value);
  Log& kv(std::string_view key, bool value) { return kv(key, value ? "true" : "false"); }

 private:
  void start_field(std::string_view key);                 // " key="
  Log& raw(std::string_view key, std::string_view text);  // a number: never quoted
  bool enabled_;
  std::string line_;
};

}  // namespace embody::server
