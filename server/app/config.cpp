#include "app/config.h"

#include <arpa/inet.h>

#include <charconv>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

namespace embody::server {
namespace {

struct Option {
  const char* name;  // flag without "--", JSON key with '-' replaced by '_'
  const char* meta;  // value placeholder; nullptr for booleans
  const char* help;
  std::function<void(Config&, const std::string&)> set;
  std::function<std::string(const Config&)> show;
};

std::string env_name(const char* name) {
  std::string out = "EMBODY_";
  for (const char* p = name; *p; ++p) {
    out.push_back(*p == '-' ? '_'
                            : static_cast<char>(std::toupper(static_cast<unsigned char>(*p))));
  }
  return out;
}

std::string json_key(const char* name) {
  std::string out = name;
  for (char& c : out) {
    if (c == '-')
      c = '_';
  }
  return out;
}

template <typename T>
T parse_number(const std::string& name, const std::string& text) {
  T value{};
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end) {
    throw ConfigError("--" + name + ": not a number: '" + text + "'");
  }
  return value;
}

double parse_double(const std::string& name, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    throw ConfigError("--" + name + ": not a number: '" + text + "'");
  }
  return v;
}

bool parse_bool(const std::string& name, const std::string& text) {
  if (text.empty() || text == "1" || text == "true" || text == "yes" || text == "on")
    return true;
  if (text == "0" || text == "false" || text == "no" || text == "off")
    return false;
  throw ConfigError("--" + name + ": not a boolean: '" + text + "'");
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) {
    while (!item.empty() && item.front() == ' ')
      item.erase(item.begin());
    while (!item.empty() && item.back() == ' ')
      item.pop_back();
    if (!item.empty())
      out.push_back(item);
  }
  return out;
}

#define EMBODY_STR(field)                               \
  [](Config& c, const std::string& v) { c.field = v; }, \
      [](const Config& c) { return c.field.empty() ? std::string("\"\"") : c.field; }
#define EMBODY_INT(field, type)                                                     \
  [](Config& c, const std::string& v) { c.field = parse_number<type>(#field, v); }, \
      [](const Config& c) { return std::to_string(c.field); }
#define EMBODY_DBL(field)                                                     \
  [](Config& c, const std::string& v) { c.field = parse_double(#field, v); }, \
      [](const Config& c) {                                                   \
        std::ostringstream s;                                                 \
        s << c.field;                                                         \
        return s.str();                                                       \
      }
#define EMBODY_BOOL(field)                                                  \
  [](Config& c, const std::string& v) { c.field = parse_bool(#field, v); }, \
      [](const Config& c) { return std::string(c.field ? "true" : "false"); }

const std::vector<Option>& options() {
  static const std::vector<Option> kOptions = {
      {"listen", "ADDR", "address to listen on (non-loopback needs --token-secret)",
       EMBODY_STR(listen)},
      {"port", "PORT", "TCP port for HTTP and WebSocket; 0 = ephemeral",
       EMBODY_INT(port, std::uint16_t)},
      {"port-file", "FILE", "write the bound port to FILE once listening", EMBODY_STR(port_file)},
      {"web-root", "DIR", "serve static files from DIR at / (e.g. clients/web/dist)",
       EMBODY_STR(web_root)},
      {"metrics-listen", "HOST:PORT",
       "serve /metrics (and /healthz, /readyz) on this plain-HTTP address only, not on --port",
       EMBODY_STR(metrics_listen)},
      {"tls-cert", "FILE", "PEM certificate chain; with --tls-key serves https:// and wss://",
       EMBODY_STR(tls_cert)},
      {"tls-key", "FILE", "PEM private key for --tls-cert", EMBODY_STR(tls_key)},
      {"token-secret", "SECRET",
       "HMAC-SHA256 secret for join tokens; when set every join needs a valid token",
       [](Config& c, const std::string& v) { c.token_secret = v; },
       [](const Config& c) { return std::string(c.token_secret.empty() ? "\"\"" : "(set)"); }},
      {"allow-insecure-public", nullptr,
       "allow listening on a non-loopback address without a token secret",
       EMBODY_BOOL(allow_insecure_public)},
      {"allowed-origin", "ORIGIN[,ORIGIN]",
       "browser Origins allowed to open the WebSocket (exact match); default: loopback origins",
       [](Config& c, const std::string& v) {
         for (auto& o : split_list(v))
           c.allowed_origins.push_back(o);
       },
       [](const Config& c) {
         std::string s;
         for (const auto& o : c.allowed_origins)
           s += (s.empty() ? "" : ",") + o;
         return s.empty() ? std::string("(loopback)") : s;
       }},
      {"conformance", nullptr, "test profile: echo WebSocket at /conformance/echo (Autobahn)",
       EMBODY_BOOL(conformance)},
      {"frame-debug", nullptr,
       "frames carry each avatar's centre of mass and pressure (+14 bytes each; debug overlay)",
       EMBODY_BOOL(frame_debug)},
      {"tick-hz", "HZ", "simulation tick rate, 30..120", EMBODY_INT(tick_hz, int)},
      {"solve-threads", "N", "threads solving avatars, tick thread included (1..8)",
       EMBODY_INT(solve_threads, int)},
      {"io-threads", "N", "network threads (1..8)", EMBODY_INT(io_threads, int)},
      {"max-connections", "N", "WebSocket sessions at once", EMBODY_INT(max_connections, int)},
      {"max-pending", "N", "connections accepted but not joined yet, in all",
       EMBODY_INT(max_pending, int)},
      {"max-pending-per-address", "N",
       "connections accepted but not joined yet, from one source address",
       EMBODY_INT(max_pending_per_address, int)},
      {"max-rooms", "N", "rooms at once", EMBODY_INT(max_rooms, int)},
      {"max-room-size", "N", "avatars per room", EMBODY_INT(max_room_size, int)},
      {"record", "DIR", "record every room's input stream into DIR", EMBODY_STR(record_dir)},
      {"replay", "FILE", "replay a recording through the tick offline, verify its frames, exit",
       EMBODY_STR(replay_file)},
      {"replay-frames-out", "FILE", "with --replay: write every replayed frame to FILE",
       EMBODY_STR(replay_frames_out)},
      {"demo", "N", "start N in-process bots replaying bundled mocap", EMBODY_INT(demo_bots, int)},
      {"demo-room", "ROOM", "room the demo bots join", EMBODY_STR(demo_room)},
      {"mocap-dir", "DIR",
       "bundled motion capture: the demo bots' *.bvh clips, and with DIR/corpus the match gait's "
       "database",
       EMBODY_STR(mocap_dir)},
      {"gait", "auto|match|rules",
       "lower body: match (motion matching on the clips of --mocap-dir), rules (the rule gait), "
       "or auto (match when --mocap-dir has clips, else rules)",
       EMBODY_STR(gait)},
      {"read-message-max", "BYTES", "largest WebSocket message accepted (larger closes 1009)",
       EMBODY_INT(read_message_max, std::uint32_t)},
      {"pose-rate-hz", "HZ", "sustained poses per second per connection", EMBODY_DBL(pose_rate_hz)},
      {"pose-burst", "N", "pose rate limiter burst (token bucket depth)", EMBODY_DBL(pose_burst)},
      {"control-rate-hz", "HZ",
       "sustained control messages (join, calibrate, leave, ping, bad text) per second per "
       "connection",
       EMBODY_DBL(control_rate_hz)},
      {"control-burst", "N", "control-message rate limiter burst (its own token bucket)",
       EMBODY_DBL(control_burst)},
      {"send-buffer-bytes", "BYTES", "SO_SNDBUF of each client socket (bounds memory per client)",
       EMBODY_INT(send_buffer_bytes, int)},
      {"stall-timeout-ms", "MS", "disconnect a client whose socket accepts nothing for MS",
       EMBODY_INT(stall_timeout_ms, int)},
      {"idle-timeout-s", "S",
       "close a joined connection that sent no pose for S (4902); silent sockets too",
       EMBODY_INT(idle_timeout_s, int)},
      {"handshake-timeout-s", "S", "HTTP request / WebSocket handshake deadline",
       EMBODY_INT(handshake_timeout_s, int)},
      {"join-timeout-s", "S", "a WebSocket must send join within S",
       EMBODY_INT(join_timeout_s, int)},
      {"max-speed-mps", "M/S", "tracked device speed above which a pose is an impossible jump",
       EMBODY_DBL(max_speed_mps)},
      {"log-level", "LEVEL", "debug, info, warn or error", EMBODY_STR(log_level)},
      {"make-token", "ROOM,USER,TTL_S",
       "print a join token signed with --token-secret, valid for TTL_S seconds, and exit",
       EMBODY_STR(make_token)},
  };
  return kOptions;
}

const Option* find_option(const std::string& name) {
  for (const auto& o : options()) {
    if (name == o.name)
      return &o;
  }
  return nullptr;
}

std::string json_to_text(const nlohmann::json& v) {
  if (v.is_string())
    return v.get<std::string>();
  if (v.is_boolean())
    return v.get<bool>() ? "true" : "false";
  if (v.is_array()) {
    std::string s;
    for (const auto& e : v)
      s += (s.empty() ? "" : ",") + json_to_text(e);
    return s;
  }
  return v.dump();
}

// An IP literal (v4 or v6) or "localhost": what the listener can bind without a resolver.
bool is_bindable_address(const std::string& address) {
  if (address == "localhost") {
    return true;
  }
  unsigned char buffer[16];
  return inet_pton(AF_INET, address.c_str(), buffer) == 1 ||
         inet_pton(AF_INET6, address.c_str(), buffer) == 1;
}
}  // namespace

bool is_loopback_address(const std::string& address) {
  return address == "localhost" || address == "::1" || address.rfind("127.", 0) == 0;
}

void Config::validate() const {
  if (!is_bindable_address(listen)) {
    throw ConfigError("--listen must be an IP address or localhost, not '" + listen +
                      "' (the port is --port)");
  }
  if (tick_hz < 30 || tick_hz > 120)
    throw ConfigError("--tick-hz must be within 30..120");
  if (gait != "auto" && gait != "match" && gait != "rules")
    throw ConfigError("--gait must be auto, match or rules, not '" + gait + "'");
  if (solve_threads < 1 || solve_threads > 8)
    throw ConfigError("--solve-threads must be 1..8");
  if (io_threads < 1 || io_threads > 8)
    throw ConfigError("--io-threads must be 1..8");
  if (max_connections < 1)
    throw ConfigError("--max-connections must be positive");
  if (max_pending < 1 || max_pending_per_address < 1 || max_pending_per_address > max_pending)
    throw ConfigError("--max-pending must be >= 1, --max-pending-per-address 1..--max-pending");
  if (!metrics_listen.empty()) {
    const auto colon = metrics_listen.rfind(':');
    const std::string port_text =
        colon == std::string::npos ? "" : metrics_listen.substr(colon + 1);
    if (colon == 0 || port_text.empty() || port_text.size() > 5 ||
        port_text.find_first_not_of("0123456789") != std::string::npos ||
        std::stoul(port_text) > 65535) {
      throw ConfigError("--metrics-listen must be HOST:PORT");
    }
  }
  if (max_rooms < 1)
    throw ConfigError("--max-rooms must be positive");
  if (max_room_size < 1 || max_room_size > 64)
    throw ConfigError("--max-room-size must be 1..64");
  if (read_message_max < 256 || read_message_max > (64u << 20)) {
    throw ConfigError("--read-message-max must be within 256..67108864");
  }
  if (!(pose_rate_hz > 0) || !(pose_burst >= 1)) {
    throw ConfigError("--pose-rate-hz must be > 0 and --pose-burst >= 1");
  }
  if (!(control_rate_hz > 0) || !(control_burst >= 1)) {
    throw ConfigError("--control-rate-hz must be > 0 and --control-burst >= 1");
  }
  if (send_buffer_bytes < 4096)
    throw ConfigError("--send-buffer-bytes must be >= 4096");
  if (stall_timeout_ms < 100)
    throw ConfigError("--stall-timeout-ms must be >= 100");
  if (idle_timeout_s < 1 || handshake_timeout_s < 1 || join_timeout_s < 1) {
    throw ConfigError("timeouts must be >= 1 s");
  }
  if (demo_bots < 0 || demo_bots > 1000)
    throw ConfigError("--demo must be within 0..1000");
  if (tls_cert.empty() != tls_key.empty()) {
    throw ConfigError("--tls-cert and --tls-key go together");
  }
  if (!is_loopback_address(listen) && token_secret.empty() && !allow_insecure_public) {
    throw ConfigError("refusing to listen on non-loopback address '" + listen +
                      "' without --token-secret (pass --allow-insecure-public to override)");
  }
  if (log_level != "debug" && log_level != "info" && log_level != "warn" && log_level != "error") {
    throw ConfigError("--log-level must be debug, info, warn or error");
  }
}

Config load_config(int argc, const char* const* argv) {
  return load_config(argc, argv, [](const char* n) -> const char* { return std::getenv(n); });
}

Config load_config(int argc, const char* const* argv, const char* (*getenv_fn)(const char*)) {
  Config config;
  // Pass 1: flags into (name, value) pairs; find --config, --help and --version.
  std::vector<std::pair<const Option*, std::string>> flags;
  std::string config_file;
  if (const char* env = getenv_fn("EMBODY_CONFIG"))
    config_file = env;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      config.help = true;
      continue;
    }
    if (arg == "--version") {
      config.version = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0)
      throw ConfigError("unexpected argument '" + arg + "' (see --help)");
    std::string name = arg.substr(2);
    std::string value;
    bool has_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    if (name == "config") {
      if (!has_value) {
        if (i + 1 >= argc)
          throw ConfigError("--config needs a FILE");
        value = argv[++i];
      }
      config_file = value;
      continue;
    }
    const Option* opt = find_option(name);
    if (opt == nullptr)
      throw ConfigError("unknown option --" + name + " (see --help)");
    if (!has_value) {
      if (opt->meta == nullptr) {
        value = "true";
      } else {
        if (i + 1 >= argc)
          throw ConfigError("--" + name + " needs a value " + opt->meta);
        value = argv[++i];
      }
    }
    flags.emplace_back(opt, value);
  }
  // Pass 2: JSON file.
  if (!config_file.empty()) {
    std::ifstream in(config_file);
    if (!in)
      throw ConfigError("--config: cannot open '" + config_file + "'");
    nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
    if (doc.is_discarded() || !doc.is_object()) {
      throw ConfigError("--config: '" + config_file + "' is not a JSON object");
    }
    for (const auto& [key, value] : doc.items()) {
      const Option* match = nullptr;
      for (const auto& o : options()) {
        if (json_key(o.name) == key || key == o.name)
          match = &o;
      }
      if (match == nullptr)
        throw ConfigError("--config: unknown key '" + key + "'");
      match->set(config, json_to_text(value));
    }
  }
  // Pass 3: environment.
  for (const auto& o : options()) {
    if (const char* env = getenv_fn(env_name(o.name).c_str()))
      o.set(config, env);
  }
  // Pass 4: flags (lists given as flags replace lists from file or environment).
  bool origins_reset = false;
  for (const auto& [opt, value] : flags) {
    if (std::string(opt->name) == "allowed-origin" && !origins_reset) {
      config.allowed_origins.clear();
      origins_reset = true;
    }
    opt->set(config, value);
  }
  return config;
}

std::string config_help() {
  std::ostringstream out;
  out << "embody-server: solves full bodies from HMD + 2 controllers and broadcasts rooms.\n\n"
         "Usage: embody-server [OPTIONS]\n\n"
         "Precedence: defaults < --config FILE (JSON object, keys as below with '_') <\n"
         "environment (EMBODY_<NAME>) < flags. Every option is also --name=value.\n\n";
  out << "  --config FILE  (EMBODY_CONFIG)\n      JSON configuration file\n";
  const Config defaults;
  for (const auto& o : options()) {
    out << "  --" << o.name;
    if (o.meta)
      out << " " << o.meta;
    out << "  (" << env_name(o.name) << ", default " << o.show(defaults) << ")\n      " << o.help
        << "\n";
  }
  out << "  --help, --version\n";
  return out.str();
}

}  // namespace embody::server
