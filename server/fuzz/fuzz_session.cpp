// libFuzzer target: the avatar session's state machine driven by arbitrary input, without
// sockets. Up to two clients talk to AvatarSession over Beast's in-memory test stream and a real
// Hub ticked by hand: handshake (a well-formed upgrade, or the request's bytes from the input),
// then join / calibrate / poses / ping / leave / close frames / raw bytes / hub ticks / frames and
// server closes, in any order and with any payload.
//
// It must never crash, leak or trip a sanitizer, and after every run these hold:
//   - every byte the server sent is a valid WebSocket stream whose text messages decode as
//     server messages (proto::decode_server_text) and whose binary messages decode as frames;
//   - once the clients are gone and the hub has ticked, no session object, open-session entry,
//     pending slot, connection, room or avatar is left (no ghost avatars).
//
// Time does not pass inside a run (the deadlines of 1 s and more never fire): the join, idle
// and stall timeouts are covered by tests/server/net/avatar_session_test.cpp instead.
#include <fuzzer/FuzzedDataProvider.h>

#include <boost/beast/_experimental/test/stream.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "embody/proto/binary.h"
#include "embody/proto/text.h"
#include "embody/proto/token.h"
#include "net/avatar_session_impl.h"
#include "net/request.h"
#include "sim/log.h"

namespace embody::server {
namespace {

using TestStream = beast::test::stream;
using Session = AvatarSession<TestStream>;

constexpr std::string_view kSecret = "fuzz-secret";
constexpr std::array<std::string_view, 3> kRooms = {"lobby", "room-2", "a"};
constexpr std::array<std::string_view, 2> kUsers = {"ana", "ben"};
constexpr std::size_t kMaxPeers = 2;

/// Prints what broke and aborts, so libFuzzer records the input as a crash.
[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_session: %s\n", what);
  std::abort();
}

/// One client-to-server WebSocket frame: `first` is the FIN/RSV/opcode byte as given, the
/// payload is masked with a fixed key when `masked` (clients must mask: RFC 6455 §5.3).
std::string client_frame(std::uint8_t first, std::string_view payload, bool masked = true) {
  std::string out;
  out.push_back(static_cast<char>(first));
  const std::uint8_t mask_bit = masked ? 0x80 : 0x00;
  const std::size_t n = payload.size();
  if (n < 126) {
    out.push_back(static_cast<char>(mask_bit | n));
  } else if (n < 65536) {
    out.push_back(static_cast<char>(mask_bit | 126));
    out.push_back(static_cast<char>(n >> 8));
    out.push_back(static_cast<char>(n & 0xff));
  } else {
    out.push_back(static_cast<char>(mask_bit | 127));
    for (int shift = 56; shift >= 0; shift -= 8)
      out.push_back(static_cast<char>((static_cast<std::uint64_t>(n) >> shift) & 0xff));
  }
  constexpr std::array<std::uint8_t, 4> kKey = {0x3a, 0x91, 0x5c, 0xe7};
  if (masked)
    out.append(reinterpret_cast<const char*>(kKey.data()), kKey.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto byte = static_cast<std::uint8_t>(payload[i]);
    out.push_back(static_cast<char>(masked ? byte ^ kKey[i % 4] : byte));
  }
  return out;
}

/// Checks the server-to-client bytes of one connection as they arrive: the 101 answer, then
/// unmasked, unfragmented frames whose messages a client can decode.
class ServerOutputCheck {
 public:
  /// The client sent a close frame with `code`: Beast answers a close with its code echoed, and
  /// it accepts codes RFC 6455 leaves undefined (5000 and up; Autobahn's 7.13 cases are
  /// informational), so the echo may carry one.
  void client_closed_with(int code) { echo_codes_.push_back(code); }

  void feed(std::string_view bytes) {
    if (refused_)
      return;  // Beast's error answer to a bad upgrade, then nothing the check reads
    rx_.append(bytes);
    if (!past_http_) {
      const std::size_t end = rx_.find("\r\n\r\n");
      if (end == std::string::npos) {
        if (rx_.size() > 8192)
          fail("the upgrade answer has no end");
        return;
      }
      if (rx_.compare(0, 12, "HTTP/1.1 101") != 0) {
        refused_ = true;
        rx_.clear();
        return;
      }
      past_http_ = true;
      rx_.erase(0, end + 4);
    }
    while (parse_one()) {
    }
  }

 private:
  /// Consumes one whole frame from rx_; false when none is complete yet.
  bool parse_one() {
    if (rx_.size() < 2)
      return false;
    const auto b0 = static_cast<std::uint8_t>(rx_[0]);
    const auto b1 = static_cast<std::uint8_t>(rx_[1]);
    if (b1 & 0x80)
      fail("a server frame is masked");
    std::size_t header = 2;
    std::uint64_t n = b1 & 0x7f;
    if (n == 126) {
      if (rx_.size() < 4)
        return false;
      n = (static_cast<std::uint8_t>(rx_[2]) << 8) | static_cast<std::uint8_t>(rx_[3]);
      header = 4;
    } else if (n == 127) {
      if (rx_.size() < 10)
        return false;
      n = 0;
      for (int i = 2; i < 10; ++i)
        n = (n << 8) | static_cast<std::uint8_t>(rx_[i]);
      header = 10;
    }
    if (rx_.size() < header + n)
      return false;
    const std::string_view payload(rx_.data() + header, n);
    if (closed_)
      fail("the server sent a frame after its close frame");
    if ((b0 & 0x80) == 0 || (b0 & 0x70) != 0)
      fail("a server frame is fragmented or sets RSV bits");
    check_message(b0 & 0x0f, payload);
    rx_.erase(0, header + n);
    return true;
  }

  void check_message(int opcode, std::string_view payload) {
    if (opcode == 0x1) {
      proto::ServerMessage m;
      if (proto::decode_server_text(payload, m) != proto::DecodeError::kNone)
        fail("a server text message does not decode as a server message");
    } else if (opcode == 0x2) {
      proto::Frame frame;
      const std::span<const std::uint8_t> bytes(
          reinterpret_cast<const std::uint8_t*>(payload.data()), payload.size());
      if (proto::decode_frame(bytes, frame) != proto::DecodeError::kNone)
        fail("a server binary message does not decode as a frame");
    } else if (opcode == 0x8) {
      closed_ = true;
      if (payload.size() == 1)
        fail("a close frame with a one-byte payload");
      if (payload.size() >= 2) {
        const int code =
            (static_cast<std::uint8_t>(payload[0]) << 8) | static_cast<std::uint8_t>(payload[1]);
        const bool sendable = (code >= 1000 && code <= 1003) || (code >= 1007 && code <= 1014) ||
                              (code >= 3000 && code <= 4999);  // RFC 6455 §7.4
        if (!sendable &&
            std::find(echo_codes_.begin(), echo_codes_.end(), code) == echo_codes_.end()) {
          std::fprintf(stderr, "fuzz_session: close code %d\n", code);
          fail("a close frame with a code that may not be sent");
        }
      }
    } else if (opcode != 0x9 && opcode != 0xa) {
      fail("a server frame with an unknown opcode");
    }
  }

  std::string rx_;
  std::vector<int> echo_codes_;
  bool past_http_ = false;
  bool refused_ = false;
  bool closed_ = false;
};

struct Peer {
  explicit Peer(net::io_context& ioc) : client(ioc) {}
  TestStream client;
  std::weak_ptr<Session> session;
  ServerOutputCheck output;
  std::uint32_t seq = 0;
  bool connected = false;
};

/// One run's server: configuration chosen by the first input bytes, a hub ticked by hand, the
/// sessions' io_context polled after every step. Members are destroyed in reverse: the
/// io_context (and the handlers that keep sessions alive) before the state they refer to.
class World {
 public:
  explicit World(FuzzedDataProvider& in) : in_(in) {
    const std::uint8_t flags = in_.ConsumeIntegral<std::uint8_t>();
    if (flags & 0x01)
      config_.token_secret = std::string(kSecret);
    if (flags & 0x02) {  // tight budgets: reach the rate-limit replies and the 4100 close
      config_.pose_rate_hz = 2;
      config_.pose_burst = 2;
      config_.control_rate_hz = 1;
      config_.control_burst = 2;
    } else {
      config_.pose_rate_hz = 1e6;
      config_.pose_burst = 1e6;
      config_.control_rate_hz = 1e6;
      config_.control_burst = 1e6;
    }
    config_.max_room_size = (flags & 0x04) ? 1 : 32;
    config_.max_rooms = (flags & 0x08) ? 1 : 1024;
    config_.max_pending_per_address = (flags & 0x10) ? 1 : 32;
    config_.read_message_max = (flags & 0x20) ? 64 : 16384;
    HubOptions options;
    options.solve_threads = 1;
    options.max_room_size = config_.max_room_size;
    options.max_rooms = config_.max_rooms;
    options.frame_debug = (flags & 0x40) != 0;
    hub_.emplace(options, metrics_);
    hub_->set_frame_observer(
        [this](const std::string&, std::uint64_t, const SharedBytes&) { ++frames_built_; });
    state_.emplace(config_, *hub_, metrics_);
    for (std::size_t i = 0; i < kMaxPeers; ++i)
      peers_[i] = std::make_unique<Peer>(*ioc_);
  }

  ~World() {
    peers_ = {};
    ioc_.reset();  // destroys the handlers still queued, and with them the sessions
  }

  void run() {
    open(0);
    while (in_.remaining_bytes() > 0)
      step();
    finish_and_check();
  }

 private:
  void poll() {
    ioc_->restart();
    ioc_->poll();
    for (auto& p : peers_) {
      if (!p->client.str().empty()) {
        p->output.feed(p->client.str());
        p->client.clear();
      }
    }
  }

  void write(Peer& p, std::string_view bytes) {
    if (!p.connected)
      return;
    beast::error_code ec;
    net::write(p.client, net::buffer(bytes.data(), bytes.size()), ec);  // fails once closed
  }

  std::string token_for(std::string_view room) {
    switch (in_.ConsumeIntegralInRange<int>(0, 3)) {
      case 0:
        return {};
      case 1:
        return state_->tokens().sign(room, kUsers[in_.ConsumeBool()], unix_now_s() + 3600);
      case 2:
        return state_->tokens().sign(room, kUsers[in_.ConsumeBool()], unix_now_s() - 10);
      default:
        return in_.ConsumeRandomLengthString(200);
    }
  }

  std::string_view pick_room() { return kRooms[in_.ConsumeIntegralInRange<std::size_t>(0, 2)]; }

  /// The upgrade: a well-formed request (optionally with ?token=) or the input's bytes, parsed
  /// and screened as HttpSession does before it hands a stream to an AvatarSession.
  void open(std::size_t index) {
    if (!peers_[index]->session.expired())
      return;
    http::request<http::string_body> req;
    std::string query_token;
    std::string url_room;  // the upgrade URL's ?room= (empty: none)
    if (in_.ConsumeBool()) {
      const std::string raw = in_.ConsumeRandomLengthString(4096);
      http::request_parser<http::string_body> parser;
      parser.header_limit(8192);
      parser.body_limit(1024);
      parser.eager(true);
      beast::error_code ec;
      parser.put(net::buffer(raw), ec);
      if (ec || !parser.is_done())
        return;
      req = parser.release();
      const std::string_view target(req.target().data(), req.target().size());
      const std::string_view protocols(req[http::field::sec_websocket_protocol].data(),
                                       req[http::field::sec_websocket_protocol].size());
      const std::string_view origin(req[http::field::origin].data(),
                                    req[http::field::origin].size());
      (void)is_loopback_origin(origin);
      if (!websocket::is_upgrade(req) || path_of(target) != proto::kEndpointPath ||
          !offers_subprotocol(protocols, proto::kSubprotocol))
        return;
      query_token = query_param(target, "token");
      // As HttpSession does: a ?room= that is not a room name is refused before any session.
      url_room = query_param(target, proto::kRoomQueryKey);
      if (has_query_param(target, proto::kRoomQueryKey) && !proto::is_identifier(url_room))
        return;
    } else {
      std::string target(proto::kEndpointPath);
      const std::string_view room = pick_room();
      query_token = token_for(room);
      // Half the time the URL names a room (the join may then name another: room_mismatch).
      if (in_.ConsumeBool())
        url_room = std::string(room);
      if (!url_room.empty())
        target += "?" + std::string(proto::kRoomQueryKey) + "=" + url_room;
      if (!query_token.empty())
        target += (url_room.empty() ? "?token=" : "&token=") + query_token;
      req.method(http::verb::get);
      req.target(target);
      req.version(11);
      req.set(http::field::host, "127.0.0.1");
      req.set(http::field::upgrade, "websocket");
      req.set(http::field::connection, "Upgrade");
      req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
      req.set(http::field::sec_websocket_version, "13");
      req.set(http::field::sec_websocket_protocol, proto::kSubprotocol);
    }
    std::string_view refused;
    auto pending = state_->admit_pending("127.0.0.1", refused);
    if (!pending)
      return;  // HttpSession answers 503 here: no session is made
    if (peers_[index]->connected)
      peers_[index]->client.close();
    peers_[index] = std::make_unique<Peer>(*ioc_);
    Peer& p = *peers_[index];
    TestStream server_side(*ioc_);
    p.client.connect(server_side);
    p.connected = true;
    auto session = std::make_shared<Session>(std::move(server_side), 0, *state_, query_token,
                                             url_room, "127.0.0.1:fuzz", std::move(pending));
    p.session = session;
    session->run(std::move(req));
    poll();
  }

  std::string join_text() {
    const std::string_view room = pick_room();
    nlohmann::json j = {{"type", "join"}, {"version", proto::kProtocolVersion}, {"room", room}};
    j["name"] = in_.ConsumeBool() ? std::string("Ana") : in_.ConsumeRandomLengthString(80);
    nlohmann::json profile = {{"sex", in_.ConsumeBool() ? "female" : "male"},
                              {"mass_kg", in_.ConsumeFloatingPointInRange<double>(20, 250)}};
    if (in_.ConsumeBool())
      profile["height_m"] = in_.ConsumeFloatingPointInRange<double>(0.5, 2.6);
    j["profile"] = profile;
    if (const std::string token = token_for(room); !token.empty())
      j["token"] = token;
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }

  std::string calibrate_text() {
    nlohmann::json j = {{"type", "calibrate"}, {"version", proto::kProtocolVersion}};
    if (in_.ConsumeBool())
      j["sex"] = in_.ConsumeBool() ? "female" : "male";
    if (in_.ConsumeBool())
      j["mass_kg"] = in_.ConsumeFloatingPointInRange<double>(-10, 400);
    if (in_.ConsumeBool())
      j["height_m"] = in_.ConsumeFloatingPointInRange<double>(-1, 4);
    return j.dump();
  }

  /// A standing pose moved by input-chosen offsets (or raw float bits, NaN included), seq
  /// counting up unless the input repeats or rewinds it.
  proto::PoseMessage pose(Peer& p) {
    proto::PoseMessage m;
    const int seq_step = in_.ConsumeIntegralInRange<int>(-1, 2);
    p.seq = static_cast<std::uint32_t>(static_cast<std::int64_t>(p.seq) + seq_step);
    m.seq = p.seq;
    m.client_time_s = p.seq / 90.0;
    m.valid_mask = in_.ConsumeBool() ? 0b111 : in_.ConsumeIntegral<std::uint8_t>();
    const std::array<proto::Vec3, 3> base = {proto::Vec3{0.f, 1.65f, 0.f},
                                             proto::Vec3{-0.25f, 1.0f, -0.15f},
                                             proto::Vec3{0.25f, 1.0f, -0.15f}};
    for (std::size_t d = 0; d < base.size(); ++d) {
      m.devices[d].position_ws = base[d];
      if (in_.ConsumeBool()) {
        m.devices[d].position_ws.x += in_.ConsumeFloatingPointInRange<float>(-2.f, 2.f);
        m.devices[d].position_ws.y += in_.ConsumeFloatingPointInRange<float>(-2.f, 2.f);
        m.devices[d].position_ws.z += in_.ConsumeFloatingPointInRange<float>(-2.f, 2.f);
      }
      if (in_.ConsumeBool()) {
        const float angle = in_.ConsumeFloatingPointInRange<float>(-3.2f, 3.2f);
        m.devices[d].orientation_ws = {0.f, std::sin(angle / 2), 0.f, std::cos(angle / 2)};
      }
    }
    return m;
  }

  std::string pose_binary(Peer& p) {
    const proto::PoseMessage m = pose(p);
    std::vector<std::uint8_t> bytes(proto::measure_pose_binary());
    if (!proto::encode_pose_binary(m, bytes).ok())
      return {};  // an out-of-range value the encoder refuses: send nothing
    std::string out(bytes.begin(), bytes.end());
    if (in_.ConsumeBool() && !out.empty()) {  // then flip one byte: corrupt on the wire
      const std::size_t at = in_.ConsumeIntegralInRange<std::size_t>(0, out.size() - 1);
      out[at] = static_cast<char>(out[at] ^ in_.ConsumeIntegral<std::uint8_t>());
    }
    return out;
  }

  /// A well-formed frame with no avatars (what the check decodes must be a frame).
  SharedBytes injected_frame() const {
    proto::FrameHeader header;
    header.tick = static_cast<std::uint32_t>(tick_);
    const std::vector<proto::AvatarState> none;
    std::vector<std::uint8_t> bytes(proto::measure_frame(none));
    if (!proto::encode_frame(header, none, bytes).ok())
      fail("an empty frame does not encode");
    return std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
  }

  void step() {
    const std::uint8_t op = in_.ConsumeIntegral<std::uint8_t>();
    const std::size_t index = (op >> 7) % kMaxPeers;
    Peer& p = *peers_[index];
    constexpr std::uint8_t kText = 0x81, kBinary = 0x82;
    switch (op & 0x0f) {
      case 0:
        write(p, client_frame(kText, in_.ConsumeRandomLengthString(4096)));
        break;
      case 1:
        write(p, client_frame(kBinary, in_.ConsumeRandomLengthString(512)));
        break;
      case 2: {  // any header byte (fragments, control frames, RSV bits, bad opcodes)
        const auto first = in_.ConsumeIntegral<std::uint8_t>();
        const bool masked = in_.ConsumeIntegralInRange<int>(0, 7) != 0;
        const std::string payload = in_.ConsumeRandomLengthString(300);
        if ((first & 0x0f) == 0x8 && payload.size() >= 2)
          p.output.client_closed_with((static_cast<std::uint8_t>(payload[0]) << 8) |
                                      static_cast<std::uint8_t>(payload[1]));
        write(p, client_frame(first, payload, masked));
        break;
      }
      case 3:
        write(p, in_.ConsumeRandomLengthString(64));
        break;
      case 4:
        write(p, client_frame(kText, join_text()));
        break;
      case 5:
        write(p, client_frame(kBinary, pose_binary(p)));
        break;
      case 6:
        write(p, client_frame(kText, calibrate_text()));
        break;
      case 7:
        write(p, client_frame(kText, R"({"type":"leave","version":1})"));
        break;
      case 8:
        write(p, client_frame(kText, proto::to_text(proto::PingMessage{
                                         in_.ConsumeFloatingPointInRange<double>(0, 1e6)})));
        break;
      case 9:
        hub_->run_tick(tick_++);
        break;
      case 10:
        if (auto s = p.session.lock())
          s->send_frame(injected_frame());  // as the room fan-out would
        break;
      case 11:
        if (auto s = p.session.lock())
          in_.ConsumeBool() ? s->shutdown_close() : s->replaced_close();
        break;
      case 12:  // the peer goes away without a closing handshake
        if (p.connected) {
          p.client.close();
          p.connected = false;
        }
        break;
      case 13: {  // the client closes with any code
        const auto code = in_.ConsumeIntegral<std::uint16_t>();
        std::string payload{static_cast<char>(code >> 8), static_cast<char>(code & 0xff)};
        payload += in_.ConsumeRandomLengthString(40);
        p.output.client_closed_with(code);
        write(p, client_frame(0x88, payload));
        break;
      }
      case 14:
        open(index);
        break;
      default:
        write(p, client_frame(kText, proto::to_text(pose(p))));
        break;
    }
    poll();
  }

  /// The peers leave; the sessions must end, and the hub must forget every avatar.
  void finish_and_check() {
    for (auto& p : peers_) {
      if (p->connected) {
        p->client.close();
        p->connected = false;
      }
    }
    for (int round = 0; round < 64 && !sessions_gone(); ++round)
      poll();
    hub_->run_tick(tick_++);
    poll();
    if (!sessions_gone())
      fail("a session outlived its peer");
    const std::uint64_t frames_before = frames_built_;
    hub_->run_tick(tick_++);
    if (frames_built_ != frames_before)
      fail("the hub still builds a frame with every client gone");
    if (state_->session_count() != 0 || metrics_.connections.load() != 0)
      fail("an open-session entry or the connections gauge is left");
    if (state_->pending_count() != 0)
      fail("a pending slot is left");
    if (metrics_.avatars.load() != 0 || metrics_.rooms.load() != 0)
      fail("an avatar or a room is left (a ghost avatar)");
    const auto rooms = nlohmann::json::parse(hub_->rooms_json());
    if (rooms["avatar_count"] != 0 || rooms["room_count"] != 0)
      fail("/v1/rooms still lists an avatar or a room");
  }

  bool sessions_gone() const {
    for (const auto& p : peers_)
      if (!p->session.expired())
        return false;
    return true;
  }

  FuzzedDataProvider& in_;
  Config config_;
  Metrics metrics_;
  std::optional<Hub> hub_;
  std::optional<SharedState> state_;
  std::optional<net::io_context> ioc_{std::in_place};
  std::array<std::unique_ptr<Peer>, kMaxPeers> peers_;
  std::uint64_t tick_ = 1;
  std::uint64_t frames_built_ = 0;
};

}  // namespace
}  // namespace embody::server

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  embody::server::set_log_level(embody::server::LogLevel::kError);  // a log line per step is slow
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  embody::server::World world(in);
  world.run();
  return 0;
}
