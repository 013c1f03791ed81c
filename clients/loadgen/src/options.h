// Command line of embody-loadgen (--help prints kHelp).
#pragma once

#include <cstdint>
#include <string>

namespace embody::loadgen {

struct Options {
  std::string url = "ws://127.0.0.1:8080/v1/avatar";
  bool allow_remote = false;
  int users = 100;
  int room_size = 20;
  std::string room_prefix = "load";
  double rate_hz = 0.0;  // poses/s per user; 0: the tick rate of the server's welcome
  double ramp_s = 2.0;
  double warmup_s = 1.0;
  double duration_s = 10.0;
  int max_connections = 5000;
  int io_threads = 1;
  std::string mocap_dir;
  double spread_m = 1.5;
  // Fault modes: shares of the users, 0..1, disjoint.
  double stalled_share = 0.0;
  double churn_share = 0.0;
  double churn_period_s = 2.0;
  double invalid_share = 0.0;
  // Reporting.
  std::string json_path;    // "-" for stdout
  std::string metrics_url;  // default: http://<host>:<port>/metrics of --url
  int server_pid = 0;
  double progress_s = 1.0;
  std::uint64_t seed = 1;
  // Verdicts (exit status 1 when violated).
  double fail_p99_ms = 0.0;  // 0: no check
  bool fail_on_missed = false;
  double min_joined_share = 1.0;  // with a fail check: healthy users that must have joined
};

extern const char* const kHelp;

// Throws std::invalid_argument with a message naming the flag; exits 0 after printing --help.
Options parse_options(int argc, char** argv);

}  // namespace embody::loadgen
