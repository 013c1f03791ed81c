// The only translation unit of the client library that includes Beast (compile time).
#include "embody/client/connection.h"

#include <array>
#include <deque>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include "embody/proto/binary.h"
#include "embody/proto/text.h"

namespace embody::client {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

std::string_view to_string(SendResult result) noexcept {
  switch (result) {
    case SendResult::kQueued:
      return "queued";
    case SendResult::kReplacedOldest:
      return "replaced_oldest";
    case SendResult::kNotOpen:
      return "not_open";
    case SendResult::kInvalid:
      return "invalid";
    case SendResult::kQueueFull:
      return "queue_full";
  }
  return "unknown";
}

bool should_reconnect(const CloseInfo& info) noexcept {
  if (info.by_us)
    return false;
  // 0: it never opened (a transport failure); otherwise the spec's rule for the code, the same in
  // every client (proto/spec/wire.json); 1006, no close frame, follows the band rule: retry.
  return info.code == 0 || proto::close_code_allows_reconnect(info.code);
}

namespace {

// The connection runs on one io_context (connection.h): its concrete executor avoids Asio's
// type-erased executor on every handler.
using PlainStream =
    beast::basic_stream<tcp, asio::io_context::executor_type, beast::unlimited_rate_policy>;
using TlsStream = beast::ssl_stream<PlainStream>;

struct Outgoing {
  std::vector<std::uint8_t> bytes;  // binary payload, or the text's characters
  bool binary = true;
  bool droppable = false;
};

// Plain and TLS streams share everything but the layers below the WebSocket.
template <typename Stream>
class Session final : public Connection, public std::enable_shared_from_this<Session<Stream>> {
 public:
  Session(asio::io_context& io, ConnectionOptions options, ConnectionHandler& handler,
          std::unique_ptr<asio::ssl::context> ssl)
      : io_(io),
        options_(std::move(options)),
        handler_(handler),
        ssl_(std::move(ssl)),
        resolver_(io),
        ws_(make_stream(io, ssl_.get())) {}

  void start() override {
    if (state_ != State::kIdle)
      return;
    state_ = State::kConnecting;
    auto self = this->shared_from_this();
    beast::get_lowest_layer(ws_).expires_after(options_.connect_timeout);
    beast::error_code ec;
    const auto address = asio::ip::make_address(options_.url.host, ec);
    if (!ec) {
      const std::array<tcp::endpoint, 1> endpoints{tcp::endpoint(address, options_.url.port)};
      beast::get_lowest_layer(ws_).async_connect(
          endpoints, [self](beast::error_code e, const tcp::endpoint&) { self->on_connect(e); });
      return;
    }
    resolver_.async_resolve(options_.url.host, std::to_string(options_.url.port),
                            [self](beast::error_code e, tcp::resolver::results_type results) {
                              self->on_resolve(e, results);
                            });
  }

  SendResult send_pose(const proto::PoseMessage& pose) override {
    std::array<std::uint8_t, proto::kPoseBinaryBytes> buffer{};
    const proto::EncodeResult r = proto::encode_pose_binary(pose, buffer);
    if (!r.ok())
      return SendResult::kInvalid;
    return send_binary(std::span<const std::uint8_t>(buffer.data(), r.size), true);
  }

  SendResult send_binary(std::span<const std::uint8_t> bytes, bool droppable) override {
    if (state_ != State::kOpen)
      return SendResult::kNotOpen;
    return enqueue(Outgoing{take_buffer(bytes), true, droppable});
  }

  SendResult send_text(std::string text) override {
    if (state_ != State::kOpen)
      return SendResult::kNotOpen;
    const auto* p = reinterpret_cast<const std::uint8_t*>(text.data());
    return enqueue(Outgoing{take_buffer({p, text.size()}), false, false});
  }

  void close(proto::CloseCode code) override {
    by_us_ = true;
    switch (state_) {
      case State::kIdle:
        state_ = State::kClosed;
        finish(CloseInfo{0, "closed before start", false, true});
        return;
      case State::kConnecting:
        cancel_transport();
        return;
      case State::kOpen:
        state_ = State::kClosing;
        close_code_ = code;
        if (!writing_)
          start_close();  // else after the queue is flushed
        return;
      case State::kClosing:
      case State::kClosed:
        return;
    }
  }

  void abort() override {
    by_us_ = true;
    if (state_ == State::kClosed)
      return;
    cancel_transport();
  }

  bool is_open() const override { return state_ == State::kOpen; }
  const ConnectionStats& stats() const override { return stats_; }
  std::size_t queued_writes() const override { return queue_.size(); }

 private:
  enum class State : std::uint8_t { kIdle, kConnecting, kOpen, kClosing, kClosed };

  static constexpr bool kTls = !std::is_same_v<Stream, PlainStream>;
  using WebSocket = websocket::stream<Stream>;

  static WebSocket make_stream(asio::io_context& io, asio::ssl::context* ssl) {
    if constexpr (kTls) {
      return WebSocket(io, *ssl);
    } else {
      (void)ssl;
      return WebSocket(io);
    }
  }

  // Outgoing payloads reuse the vectors of messages already written: a client sending 72 poses a
  // second then allocates nothing per pose.
  std::vector<std::uint8_t> take_buffer(std::span<const std::uint8_t> bytes) {
    std::vector<std::uint8_t> out;
    if (!spare_.empty()) {
      out = std::move(spare_.back());
      spare_.pop_back();
    }
    out.assign(bytes.begin(), bytes.end());
    return out;
  }
  void recycle(std::vector<std::uint8_t>&& bytes) {
    if (spare_.size() < kSpareBuffers)
      spare_.push_back(std::move(bytes));
  }

  void cancel_transport() {
    beast::error_code ignored;
    resolver_.cancel();
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

  SendResult enqueue(Outgoing message) {
    if (state_ != State::kOpen)
      return SendResult::kNotOpen;
    SendResult result = SendResult::kQueued;
    if (queue_.size() >= options_.max_queued_writes) {
      // The front may be in flight; never drop it.
      auto it = queue_.begin();
      if (writing_ && it != queue_.end())
        ++it;
      while (it != queue_.end() && !it->droppable)
        ++it;
      if (it == queue_.end()) {
        if (!message.droppable) {
          // Control messages are rare; allow them past the bound rather than lose a join/leave.
          if (queue_.size() >= options_.max_queued_writes * 4)
            return SendResult::kQueueFull;
        } else {
          ++stats_.writes_dropped;
          recycle(std::move(message.bytes));
          return SendResult::kReplacedOldest;  // the new pose is the one dropped
        }
      } else {
        recycle(std::move(it->bytes));
        queue_.erase(it);
        ++stats_.writes_dropped;
        result = SendResult::kReplacedOldest;
      }
    }
    queue_.push_back(std::move(message));
    if (!writing_)
      do_write();
    return result;
  }

  void on_resolve(beast::error_code ec, const tcp::resolver::results_type& results) {
    if (ec)
      return fail_before_open(ec, "resolve");
    auto self = this->shared_from_this();
    beast::get_lowest_layer(ws_).async_connect(
        results, [self](beast::error_code e, const tcp::endpoint&) { self->on_connect(e); });
  }

  void on_connect(beast::error_code ec) {
    if (ec)
      return fail_before_open(ec, "connect");
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ignored);
    auto self = this->shared_from_this();
    if constexpr (kTls) {
      auto& ssl_stream = ws_.next_layer();
      if (!SSL_set_tlsext_host_name(ssl_stream.native_handle(), options_.url.host.c_str())) {
        return fail_before_open(
            beast::error_code(static_cast<int>(::ERR_get_error()), asio::error::get_ssl_category()),
            "tls sni");
      }
      if (options_.tls.verify_peer) {
        ssl_stream.set_verify_callback(asio::ssl::host_name_verification(options_.url.host));
      }
      ssl_stream.async_handshake(asio::ssl::stream_base::client,
                                 [self](beast::error_code e) { self->on_tls_handshake(e); });
    } else {
      start_ws_handshake();
    }
  }

  void on_tls_handshake(beast::error_code ec) {
    if (ec)
      return fail_before_open(ec, "tls handshake");
    start_ws_handshake();
  }

  void start_ws_handshake() {
    // From here the WebSocket's own timeouts apply (handshake, close and idle with pings).
    beast::get_lowest_layer(ws_).expires_never();
    websocket::stream_base::timeout timeouts{};
    timeouts.handshake_timeout = options_.connect_timeout;
    const bool idle = options_.read && options_.idle_timeout.count() > 0;
    timeouts.idle_timeout =
        idle ? std::chrono::duration_cast<std::chrono::seconds>(options_.idle_timeout)
             : websocket::stream_base::none();
    timeouts.keep_alive_pings = idle;
    ws_.set_option(timeouts);
    ws_.set_option(websocket::stream_base::decorator(
        [origin = options_.origin](websocket::request_type& request) {
          request.set(http::field::user_agent, "embody-client/0.1");
          request.set(http::field::sec_websocket_protocol, proto::kSubprotocol);
          if (!origin.empty())
            request.set(http::field::origin, origin);
        }));
    ws_.read_message_max(proto::kMaxServerMessageBytes);
    ws_.auto_fragment(false);
    if (options_.fast_masking)
      ws_.secure_prng(false);
    auto self = this->shared_from_this();
    // The join's room rides in the upgrade too, so a room-affine gateway routes it (protocol.md
    // §1); the server refuses a join for another room on this connection (4008).
    target_ = options_.join.room.empty()
                  ? options_.url.target
                  : with_query_param(options_.url.target, proto::kRoomQueryKey, options_.join.room);
    ws_.async_handshake(response_, options_.url.host_header(), target_,
                        [self](beast::error_code e) { self->on_ws_handshake(e); });
  }

  void on_ws_handshake(beast::error_code ec) {
    if (ec)
      return fail_before_open(ec, "websocket handshake");
    if (by_us_) {  // close() raced the handshake
      state_ = State::kOpen;
      close(close_code_);
      return;
    }
    state_ = State::kOpen;
    opened_ = true;
    send_text(proto::to_text(options_.join));
    handler_.on_open();
    if (options_.read && state_ == State::kOpen)
      do_read();
  }

  void do_read() {
    reading_ = true;
    auto self = this->shared_from_this();
    ws_.async_read(buffer_, [self](beast::error_code e, std::size_t n) { self->on_read(e, n); });
  }

  void on_read(beast::error_code ec, std::size_t bytes) {
    reading_ = false;
    if (ec)
      return fail_after_open(ec);
    if (finished_)
      return;
    ++stats_.messages_received;
    stats_.bytes_received += bytes;
    const auto data = buffer_.cdata();
    const auto* begin = static_cast<const std::uint8_t*>(data.data());
    const std::span<const std::uint8_t> payload(begin, data.size());
    if (ws_.got_binary()) {
      handler_.on_frame_bytes(payload);
      if (options_.decode_frames) {
        const proto::DecodeError e = proto::decode_frame(payload, frame_);
        if (e == proto::DecodeError::kNone) {
          handler_.on_frame(frame_, payload.size());
        } else {
          handler_.on_decode_error(e, true);
        }
      }
    } else {
      const std::string_view text(reinterpret_cast<const char*>(begin), payload.size());
      const proto::DecodeError e = proto::decode_server_text(text, message_);
      if (e == proto::DecodeError::kNone) {
        handler_.on_message(message_);
      } else {
        handler_.on_decode_error(e, false);
      }
    }
    buffer_.consume(buffer_.size());
    if (!finished_ && (state_ == State::kOpen || state_ == State::kClosing)) {
      do_read();
    }
  }

  void do_write() {
    writing_ = true;
    Outgoing& front = queue_.front();
    ws_.binary(front.binary);
    auto self = this->shared_from_this();
    ws_.async_write(asio::buffer(front.bytes),
                    [self](beast::error_code e, std::size_t n) { self->on_write(e, n); });
  }

  void on_write(beast::error_code ec, std::size_t bytes) {
    writing_ = false;
    if (finished_)
      return;
    if (ec)
      return fail_after_open(ec);
    ++stats_.messages_sent;
    stats_.bytes_sent += bytes;
    recycle(std::move(queue_.front().bytes));
    queue_.pop_front();
    if (state_ == State::kClosing) {
      if (!queue_.empty())
        return do_write();
      return start_close();
    }
    if (!queue_.empty() && state_ == State::kOpen)
      do_write();
  }

  void start_close() {
    if (close_sent_)
      return;
    close_sent_ = true;
    auto self = this->shared_from_this();
    ws_.async_close(websocket::close_reason(static_cast<std::uint16_t>(close_code_)),
                    [self](beast::error_code e) { self->on_close(e); });
  }

  void on_close(beast::error_code ec) {
    // With a read in flight, the read completes with `closed` and reports; else report here.
    if (reading_)
      return;
    if (ec && ec != websocket::error::closed)
      return fail_after_open(ec);
    finish(close_info_from_reason());
  }

  CloseInfo close_info_from_reason() const {
    CloseInfo info;
    info.opened = opened_;
    info.by_us = by_us_;
    const auto& reason = ws_.reason();
    info.code = reason.code == websocket::close_code::none
                    ? std::uint16_t{1005}
                    : static_cast<std::uint16_t>(reason.code);
    info.reason = std::string(reason.reason.data(), reason.reason.size());
    return info;
  }

  void fail_before_open(beast::error_code ec, const char* what) {
    finish(CloseInfo{0, std::string(what) + ": " + ec.message(), false, by_us_});
  }

  void fail_after_open(beast::error_code ec) {
    if (finished_)
      return;
    if (ec == websocket::error::closed)
      return finish(close_info_from_reason());
    if (writing_ || reading_) {
      // Let the other operation complete (it fails too) before reporting once.
      cancel_transport();
      pending_error_ = ec;
      return;
    }
    if (pending_error_)
      ec = *pending_error_;
    finish(
        CloseInfo{opened_ ? std::uint16_t{1006} : std::uint16_t{0}, ec.message(), opened_, by_us_});
  }

  void finish(CloseInfo info) {
    if (finished_)
      return;
    finished_ = true;
    state_ = State::kClosed;
    queue_.clear();
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
    handler_.on_closed(info);
  }

  asio::io_context& io_;
  ConnectionOptions options_;
  ConnectionHandler& handler_;
  std::unique_ptr<asio::ssl::context> ssl_;  // before ws_: the stream refers to it
  tcp::resolver resolver_;
  WebSocket ws_;
  websocket::response_type response_;
  std::string target_;  // the upgrade target: the URL's, with ?room= of the join
  beast::flat_buffer buffer_;
  std::deque<Outgoing> queue_;
  static constexpr std::size_t kSpareBuffers = 4;
  std::vector<std::vector<std::uint8_t>> spare_;
  proto::Frame frame_;
  proto::ServerMessage message_;
  ConnectionStats stats_;
  std::optional<beast::error_code> pending_error_;
  proto::CloseCode close_code_ = proto::CloseCode::kNormal;
  State state_ = State::kIdle;
  bool writing_ = false;
  bool reading_ = false;
  bool close_sent_ = false;
  bool opened_ = false;
  bool by_us_ = false;
  bool finished_ = false;
};

}  // namespace

std::shared_ptr<Connection> Connection::create(asio::io_context& io, ConnectionOptions options,
                                               ConnectionHandler& handler) {
  if (options.url.host.empty())
    throw std::invalid_argument("connection URL has no host");
  if (options.max_queued_writes == 0)
    options.max_queued_writes = 1;
  if (!options.url.tls) {
    return std::make_shared<Session<PlainStream>>(io, std::move(options), handler, nullptr);
  }
  auto ssl = std::make_unique<asio::ssl::context>(asio::ssl::context::tls_client);
  beast::error_code ec;
  if (options.tls.verify_peer) {
    if (options.tls.ca_file.empty()) {
      ssl->set_default_verify_paths(ec);
    } else {
      ssl->load_verify_file(options.tls.ca_file, ec);
    }
    if (ec)
      throw std::invalid_argument("TLS trust store: " + ec.message());
    ssl->set_verify_mode(asio::ssl::verify_peer);
  } else {
    ssl->set_verify_mode(asio::ssl::verify_none);
  }
  return std::make_shared<Session<TlsStream>>(io, std::move(options), handler, std::move(ssl));
}

}  // namespace embody::client
