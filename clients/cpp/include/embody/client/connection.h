// One WebSocket connection to embody-server, asynchronous, on a caller's Asio io_context: connect
// (ws:// or wss://), offer the `embody.v1` subprotocol, send the join, read and decode every
// server message, and write with one write in flight and a bounded queue.
//
// This is the building block for programs that run many connections on a few threads (the load
// generator). Game clients want `Client` (client.h), which adds a network thread, a polling API
// and reconnects on top of this.
//
// Threading: every member function and every handler callback runs on the io_context's thread.
// Run the io_context on ONE thread (or post into it); the connection has no strand of its own.
// Errors are values: nothing here throws after create().
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "embody/client/url.h"
#include "embody/proto/messages.h"
#include "embody/proto/wire.h"

namespace boost::asio {
class io_context;
}  // namespace boost::asio

namespace embody::client {

enum class SendResult : std::uint8_t {
  kQueued = 0,      // queued (and written as soon as the one write in flight completes)
  kReplacedOldest,  // queued; the queue was full and its oldest droppable message was dropped
  kNotOpen,         // the WebSocket is not open (connecting, closing or closed): dropped
  kInvalid,         // the encoder refused the message (NaN, non-unit quaternion, ...): dropped
  kQueueFull,       // a non-droppable message found the queue full of non-droppable messages
};
std::string_view to_string(SendResult result) noexcept;

// How a connection ended; handed to ConnectionHandler::on_closed exactly once.
struct CloseInfo {
  // The close code the server sent (proto::CloseCode values, RFC 6455 codes); 1006 when an open
  // WebSocket ended without a close frame; 0 when it never opened (resolve, connect, TLS or
  // handshake failure).
  std::uint16_t code = 0;
  std::string reason;   // the server's close reason, or the transport error's message
  bool opened = false;  // the WebSocket handshake had completed
  bool by_us = false;   // close() or abort() was called
};

// Whether connecting again unchanged may succeed (docs/protocol.md §8): false for our own closes,
// true when it never opened or ended without a close frame (1006), else the spec's rule for the
// code (proto::close_code_allows_reconnect: 1001, 1011, 41xx, 42xx and 4902 yes; 1000, the other
// RFC 6455 codes, 40xx, 4900 and 4901 no).
bool should_reconnect(const CloseInfo& info) noexcept;

struct TlsOptions {
  bool verify_peer = true;  // check the certificate chain and the host name
  std::string ca_file;      // PEM bundle; empty: the system's default paths
};

struct ConnectionOptions {
  Url url;                  // ws:// or wss://; the path is normally proto::kEndpointPath
  proto::JoinMessage join;  // sent first, as soon as the WebSocket is open
  std::string origin;       // Origin header; empty: none (non-browser clients send none)
  // Connect deadline: resolve + TCP + TLS + WebSocket handshake. Also bounds the close handshake.
  std::chrono::milliseconds connect_timeout{5000};
  // With read: close when nothing arrives for this long, pinging at half of it (Beast's idle
  // timeout). Zero: no idle timeout, the caller watches the connection; this also saves Beast
  // re-arming a timer on every message read (the load generator, thousands of connections).
  std::chrono::seconds idle_timeout{20};
  // Queued outgoing messages beyond which the oldest droppable one (a pose) is dropped.
  std::size_t max_queued_writes = 16;
  bool decode_frames = true;  // false: binary messages only reach on_frame_bytes
  bool read = true;           // false: never read after the handshake (a stalled consumer)
  // Masking keys from a fast non-cryptographic generator instead of Beast's secure one
  // (websocket::stream::secure_prng(false)). RFC 6455 wants unpredictable keys to protect
  // intermediaries from browser scripts; a load tool talking to our own server may skip that.
  bool fast_masking = false;
  TlsOptions tls;
};

class ConnectionHandler {
 public:
  virtual ~ConnectionHandler() = default;
  virtual void on_open() {}  // the WebSocket is open and the join is queued
  // A decoded text message: welcome, avatar_joined, avatar_updated, avatar_left, error, pong.
  virtual void on_message(const proto::ServerMessage& /*message*/) {}
  // Every binary message as received, before decoding (sizes, timestamps, custom decoding).
  virtual void on_frame_bytes(std::span<const std::uint8_t> /*bytes*/) {}
  // A decoded frame (when ConnectionOptions::decode_frames); `frame` is reused between calls.
  virtual void on_frame(const proto::Frame& /*frame*/, std::size_t /*wire_bytes*/) {}
  // A message that did not decode; it is dropped and the connection stays open.
  virtual void on_decode_error(proto::DecodeError /*error*/, bool /*binary*/) {}
  // The last callback. The connection may be released inside it.
  virtual void on_closed(const CloseInfo& /*info*/) {}
};

// Payload bytes (WebSocket framing, TLS and TCP/IP headers not included) and message counts.
struct ConnectionStats {
  std::uint64_t bytes_sent = 0;
  std::uint64_t bytes_received = 0;
  std::uint64_t messages_sent = 0;
  std::uint64_t messages_received = 0;
  std::uint64_t writes_dropped = 0;  // droppable messages replaced in a full queue
};

class Connection {
 public:
  // `handler` must outlive the connection's on_closed. Throws std::invalid_argument only for a
  // URL without a host (start-up code); everything later reports through the handler.
  static std::shared_ptr<Connection> create(boost::asio::io_context& io, ConnectionOptions options,
                                            ConnectionHandler& handler);
  virtual ~Connection() = default;

  virtual void start() = 0;  // resolve, connect, handshake, join; once
  // Encodes (proto::encode_pose_binary) and queues a pose; poses are droppable.
  virtual SendResult send_pose(const proto::PoseMessage& pose) = 0;
  // Queues raw binary bytes, unvalidated (fault injection, tests, pre-encoded poses).
  virtual SendResult send_binary(std::span<const std::uint8_t> bytes, bool droppable) = 0;
  // Queues a JSON control message (proto::to_text(...)); never droppable.
  virtual SendResult send_text(std::string text) = 0;
  // Graceful close with this code once queued writes are flushed; on_closed follows.
  virtual void close(proto::CloseCode code = proto::CloseCode::kNormal) = 0;
  // Drops the TCP connection now (no close frame); on_closed follows.
  virtual void abort() = 0;
  virtual bool is_open() const = 0;
  virtual const ConnectionStats& stats() const = 0;
  virtual std::size_t queued_writes() const = 0;
};

}  // namespace embody::client
