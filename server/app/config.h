// Server configuration: defaults < JSON file (--config) < environment (EMBODY_*) < flags.
// Start-up code: errors are exceptions (ConfigError) with a message naming the option.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace embody::server {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Config {
  // Listening
  std::string listen = "127.0.0.1";
  std::uint16_t port = 8080;  ///< 0 picks an ephemeral port (see port_file)
  std::string port_file;      ///< written with the bound port once listening
  std::string web_root;       ///< static files served at `/` (e.g. clients/web/dist)
  /// "HOST:PORT" of a second, plain-HTTP listener for /metrics, /healthz and /readyz only; when
  /// set, the main port does not serve /metrics. Empty: none.
  std::string metrics_listen;
  std::string tls_cert;      ///< PEM certificate chain; with tls_key enables wss:// / https://
  std::string tls_key;       ///< PEM private key
  std::string token_secret;  ///< HMAC-SHA256 join-token secret; tokens required when set
  bool allow_insecure_public = false;  ///< allow a non-loopback listen address without a secret
  std::vector<std::string> allowed_origins;  ///< exact Origin values; empty = loopback origins only
  bool conformance = false;                  ///< test profile: echo WebSocket at /conformance/echo
  bool frame_debug = false;  ///< frames carry each avatar's COM and COP (debug overlay)

  // Simulation
  int tick_hz = 60;       ///< 30..120
  int solve_threads = 2;  ///< threads that solve avatars (tick thread included), 1..8
  int io_threads = 1;     ///< network threads, 1..8
  int max_connections = 4096;
  int max_pending = 512;             ///< connections accepted but not joined yet, in all
  int max_pending_per_address = 32;  ///< the same, from one source address
  int max_rooms = 1024;
  int max_room_size = 32;         ///< at most proto::kMaxAvatarsPerFrame (64)
  std::string record_dir;         ///< write each room's input stream here
  std::string replay_file;        ///< replay a recording offline and verify its frames; then exit
  std::string replay_frames_out;  ///< with --replay: also write every replayed frame here
  int demo_bots = 0;              ///< in-process bots replaying bundled mocap
  std::string demo_room = "demo";
  std::string mocap_dir = "data/mocap";  ///< the demo bots' clips; with its corpus/, the database
  /// "match": legs from the motion database (start-up fails without clips); "rules": the rule
  /// gait; "auto": match when --mocap-dir has clips, else rules (logged).
  std::string gait = "auto";

  // Limits
  std::uint32_t read_message_max = 4096;  ///< bytes; larger messages close with 1009
  double pose_rate_hz = 120.0;            ///< sustained poses per second per connection
  double pose_burst = 30.0;               ///< token-bucket depth
  double control_rate_hz = 10.0;   ///< sustained control messages (text but JSON poses) per second
  double control_burst = 20.0;     ///< their token-bucket depth (separate from the poses')
  int send_buffer_bytes = 131072;  ///< SO_SNDBUF per socket: bounds kernel memory per client
  int stall_timeout_ms = 3000;     ///< a write pending this long disconnects the reader
  int idle_timeout_s = 30;         ///< joined but no pose for this long: close 4902
  int handshake_timeout_s = 10;
  int join_timeout_s = 5;       ///< a session must join within this time
  double max_speed_mps = 12.0;  ///< faster tracked-device motion is an impossible jump

  std::string log_level = "info";
  std::string make_token;  ///< "ROOM,USER,TTL_S": print a join token signed with token_secret, exit

  bool help = false;
  bool version = false;

  /// Throws ConfigError for values out of range or contradictory combinations.
  void validate() const;
  bool tls_enabled() const { return !tls_cert.empty() || !tls_key.empty(); }
};

/// Parses argv (and `getenv` for EMBODY_*; a `--config FILE` JSON object), in precedence order.
Config load_config(int argc, const char* const* argv);
/// Same, with an explicit environment lookup for tests.
Config load_config(int argc, const char* const* argv, const char* (*getenv_fn)(const char*));

/// The `--help` text: every option, its environment variable and its default.
std::string config_help();

/// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback_address(const std::string& address);

}  // namespace embody::server
