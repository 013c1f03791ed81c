#include "sim/log.h"

#include <unistd.h>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>

namespace embody::server {
namespace {

std::atomic<int> g_level{static_cast<int>(LogLevel::kInfo)};

const char* level_name(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarn:
      return "warn";
    case LogLevel::kError:
      return "error";
  }
  return "info";
}

bool needs_quotes(std::string_view v) {
  if (v.empty())
    return true;
  for (char c : v) {
    if (c == ' ' || c == '"' || c == '=' || c == '\\' || static_cast<unsigned char>(c) < 0x20) {
      return true;
    }
  }
  return false;
}

void append_value(std::string& out, std::string_view v) {
  if (!needs_quotes(v)) {
    out.append(v);
    return;
  }
  out.push_back('"');
  for (char c : v) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out.push_back('\\');
      out.push_back(c);
    } else if (c == '\n') {
      out.append("\\n");
    } else if (u < 0x20) {
      out.push_back('?');
    } else {
      out.push_back(c);
    }
  }
  out.push_back('"');
}

}  // namespace

bool parse_log_level(std::string_view text, LogLevel& out) {
  if (text == "debug") {
    out = LogLevel::kDebug;
  } else if (text == "info") {
    out = LogLevel::kInfo;
  } else if (text == "warn" || text == "warning") {
    out = LogLevel::kWarn;
  } else if (text == "error") {
    out = LogLevel::kError;
  } else {
    return false;
  }
  return true;
}

void set_log_level(LogLevel level) {
  g_level.store(static_cast<int>(level));
}

bool log_enabled(LogLevel level) {
  return static_cast<int>(level) >= g_level.load();
}

Log::Log(LogLevel level, std::string_view event) : enabled_(log_enabled(level)) {
  if (!enabled_)
    return;
  line_.reserve(160);
  const auto now = std::chrono::system_clock::now();
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count();
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char ts[64];
  std::snprintf(ts, sizeof ts, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms % 1000));
  line_.append("ts=").append(ts).append(" level=").append(level_name(level)).append(" event=");
  append_value(line_, event);
}

Log::~Log() {
  if (!enabled_)
    return;
  line_.push_back('\n');
  // One write(2) per line: lines from different threads never interleave.
  const ssize_t ignored = ::write(STDERR_FILENO, line_.data(), line_.size());
  (void)ignored;
}

Log& Log::kv(std::string_view key, std::string_view value) {
  if (enabled_) {
    start_field(key);
    append_value(line_, value);
  }
  return *this;
}

Log& Log::kv(std::string_view key, std::int64_t value) {
  return raw(key, std::to_string(value));
}

Log& Log::kv(std::string_view key, std::uint64_t value) {
  return raw(key, std::to_string(value));
}

Log& Log::kv(std::string_view key, double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return raw(key, buf);
}

void Log::start_field(std::string_view key) {
  line_.push_back(' ');
  line_.append(key).push_back('=');
}

Log& Log::raw(std::string_view key, std::string_view text) {
  if (enabled_) {
    start_field(key);
    line_.append(text);
  }
  return *this;
}

}  // namespace embody::server
