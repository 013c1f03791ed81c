// The incoming half of AvatarSession<Stream> (avatar_session.h): reads, pose checks, the client
// messages (join, calibrate, leave, pose, ping) and rate-limited error replies. Included by
// avatar_session_impl.h.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <variant>

#include "embody/proto/text.h"
#include "net/avatar_session.h"
#include "net/clock.h"
#include "sim/log.h"

namespace embody::server {

namespace avatar_session_detail {

/// The close code Beast sent when it failed the connection on a read error, as the closes
/// metric's label; empty when the error is not such a failure (a lost connection, say).
inline std::string_view failed_close_code(beast::error_code ec) {
  if (ec == websocket::error::message_too_big)
    return "1009";  // read_message_max exceeded
  if (ec == websocket::error::bad_frame_payload)
    return "1007";  // a text message that is not UTF-8 (RFC 6455 §8.1)
  if (ec.category() == make_error_code(websocket::error::bad_opcode).category())
    return "1002";  // any other malformed frame: Beast fails it with a protocol error
  return {};
}

}  // namespace avatar_session_detail

template <class Stream>
void AvatarSession<Stream>::do_read() {
  ws_.async_read(rbuf_,
                 beast::bind_front_handler(&AvatarSession::on_read, this->shared_from_this()));
}

template <class Stream>
void AvatarSession<Stream>::on_read(beast::error_code ec, std::size_t bytes) {
  Metrics& metrics = state_.metrics();
  if (ec) {
    if (ec == websocket::error::closed) {
      const auto code = static_cast<std::uint16_t>(ws_.reason().code);
      if (!closing_)
        metrics.closes.add(std::to_string(code));
      closing_ = true;
    } else if (const std::string_view failed = avatar_session_detail::failed_close_code(ec);
               !failed.empty()) {
      // Beast has failed the connection and sent this close itself (a message above
      // read_message_max, a text message that is not UTF-8, a malformed frame).
      if (!closing_)
        metrics.closes.add(failed);
      closing_ = true;
      Log(LogLevel::kInfo, "ws_failed")
          .kv("session", session_id_)
          .kv("code", failed)
          .kv("error", ec.message());
    } else if (!closing_) {
      metrics.closes.add("abnormal");
    }
    finish();
    return;
  }
  metrics.bytes_in.fetch_add(bytes, std::memory_order_relaxed);
  metrics.messages_in.fetch_add(1, std::memory_order_relaxed);
  const auto data = rbuf_.cdata();
  if (!closing_) {
    const double now = monotonic_s();
    if (ws_.got_binary()) {
      // Every binary message from a client is a pose (protocol.md §4): it spends the pose budget
      // before it is decoded.
      if (admit(guard_.admit_pose(now), metrics.poses_rejected, "above the pose rate limit")) {
        on_binary(std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(data.data()),
                                                data.size()),
                  now);
      }
    } else {
      on_text(std::string_view(static_cast<const char*>(data.data()), data.size()), now);
    }
  }
  rbuf_.consume(rbuf_.size());
  do_read();
}

template <class Stream>
bool AvatarSession<Stream>::admit(RateVerdict verdict, LabeledCounter& rejected,
                                  std::string_view what) {
  if (verdict == RateVerdict::kAdmitted)
    return true;
  rejected.add("rate_limited");
  if (verdict == RateVerdict::kClose) {
    close(static_cast<std::uint16_t>(proto::CloseCode::kRateLimited), "rate far above the limit");
  } else {
    send_error(proto::ErrorCode::kRateLimited, what);
  }
  return false;
}

template <class Stream>
void AvatarSession<Stream>::on_binary(std::span<const std::uint8_t> bytes, double now) {
  if (!slot_) {
    state_.metrics().poses_rejected.add("not_joined");
    send_error(proto::ErrorCode::kNotJoined, "join first");
    return;
  }
  proto::PoseMessage pose;
  handle_check(guard_.check_binary(bytes, now, pose), pose);
}

template <class Stream>
void AvatarSession<Stream>::handle_check(const PoseCheck& check, const proto::PoseMessage& pose) {
  Metrics& metrics = state_.metrics();
  if (check.verdict == PoseVerdict::kAccepted) {
    metrics.poses_accepted.fetch_add(1, std::memory_order_relaxed);
    slot_->post(pose);
    last_pose_ = SteadyClock::now();
    return;
  }
  metrics.poses_rejected.add(check.reason);
  if (check.verdict == PoseVerdict::kCloseInvalid) {
    close(static_cast<std::uint16_t>(proto::CloseCode::kInvalidInput), "invalid poses persisted");
  } else {
    send_error(proto::ErrorCode::kBadPose, check.reason);
  }
}

template <class Stream>
void AvatarSession<Stream>::on_text(std::string_view text, double now) {
  Metrics& metrics = state_.metrics();
  proto::ClientMessage message;
  const proto::DecodeError error = proto::decode_client_text(text, message);
  // A JSON pose (one that decoded, or a joined session's text naming "pose" that did not) spends
  // the pose budget; every other text message spends the control budget, so pings and poses
  // never starve each other (protocol.md §8).
  const bool pose = error == proto::DecodeError::kNone
                        ? std::holds_alternative<proto::PoseMessage>(message)
                        : slot_ && text.find("\"pose\"") != std::string_view::npos;
  if (pose ? !admit(guard_.admit_pose(now), metrics.poses_rejected, "above the pose rate limit")
           : !admit(control_budget_.admit(now), metrics.controls_rejected,
                    "above the control message rate limit")) {
    return;
  }
  if (error != proto::DecodeError::kNone) {
    if (pose) {
      // A JSON pose that failed decoding counts like a bad binary pose.
      proto::PoseMessage none;
      handle_check(guard_.reject_decode(error), none);
      return;
    }
    metrics.controls_rejected.add(proto::to_string(error));
    if (error == proto::DecodeError::kBadVersion) {
      send_error(proto::ErrorCode::kBadVersion, "unsupported protocol version");
      close(static_cast<std::uint16_t>(proto::CloseCode::kUnsupportedVersion), "bad version");
      return;
    }
    if (++bad_messages_ >= kMaxBadMessagesInARow) {
      close(static_cast<std::uint16_t>(proto::CloseCode::kProtocolError), "undecodable messages");
      return;
    }
    send_error(proto::ErrorCode::kBadMessage, proto::to_string(error));
    return;
  }
  bad_messages_ = 0;
  std::visit([&](auto& m) { on_message(m, now); }, message);
}

template <class Stream>
void AvatarSession<Stream>::on_message(proto::JoinMessage& m, double) {
  if (joined_once_) {
    // One join per connection (protocol.md §3): a client that joins again is confused about its
    // state, so it is told and closed rather than left half-way.
    state_.metrics().controls_rejected.add("already_joined");
    send_error(proto::ErrorCode::kAlreadyJoined, "already joined");
    close(static_cast<std::uint16_t>(proto::CloseCode::kAlreadyJoined), "already joined");
    return;
  }
  if (!url_room_.empty() && m.room != url_room_) {
    // The proxy in front routed this connection by the URL's room (protocol.md §1): a join for
    // another room would put a member on a server that may not own that room.
    state_.metrics().controls_rejected.add("room_mismatch");
    send_error(proto::ErrorCode::kRoomMismatch, "join room differs from ?room= of the URL");
    close(static_cast<std::uint16_t>(proto::CloseCode::kRoomMismatch), "room mismatch");
    return;
  }
  std::string user;
  if (state_.tokens().enabled()) {
    const std::string token = m.token.value_or(query_token_);
    proto::JoinToken parsed;
    const TokenStatus status = state_.tokens().verify(token, m.room, unix_now_s(), &parsed);
    if (status != TokenStatus::kOk) {
      state_.metrics().handshakes_refused.add(std::string("join_token_") +
                                              std::string(to_string(status)));
      send_error(proto::ErrorCode::kBadToken, to_string(status));
      close(static_cast<std::uint16_t>(status == TokenStatus::kExpired
                                           ? proto::CloseCode::kTokenExpired
                                           : proto::CloseCode::kBadToken),
            to_string(status));
      return;
    }
    user = parsed.user;
  }
  JoinRequest request;
  request.room = m.room;
  request.name = m.name;
  request.profile = m.profile;
  request.avatar = m.avatar;
  std::shared_ptr<AvatarSlot> slot;
  const JoinError e = state_.hub().join(request, this->weak_from_this(), slot);
  if (e == JoinError::kRoomFull) {
    send_error(proto::ErrorCode::kRoomFull, "room full");
    close(static_cast<std::uint16_t>(proto::CloseCode::kRoomFull), "room full");
    return;
  }
  if (e == JoinError::kTooManyRooms) {
    send_error(proto::ErrorCode::kRoomFull, "too many rooms");
    close(static_cast<std::uint16_t>(proto::CloseCode::kServerFull), "too many rooms");
    return;
  }
  slot_ = std::move(slot);
  joined_once_ = true;
  pending_.reset();  // joined: no longer counted against the pending caps
  if (!user.empty()) {
    // The token's user is the identity: a second connection replaces the first (4901).
    user_ = user;
    if (const auto previous = state_.take_user(user_, session_id_))
      previous->replaced_close();  // close() counts it under closes{code="4901"}
  }
  last_pose_ = SteadyClock::now();
  Log(LogLevel::kInfo, "join")
      .kv("session", session_id_)
      .kv("room", m.room)
      .kv("avatar", static_cast<unsigned>(slot_->avatar_id()));
}

template <class Stream>
void AvatarSession<Stream>::on_message(proto::CalibrateMessage& m, double) {
  if (!slot_) {
    state_.metrics().controls_rejected.add("not_joined");
    send_error(proto::ErrorCode::kNotJoined, "join first");
    return;
  }
  state_.hub().calibrate(slot_, m);
}

template <class Stream>
void AvatarSession<Stream>::on_message(proto::LeaveMessage&, double) {
  if (slot_) {
    state_.hub().leave(slot_);
    slot_.reset();
  }
  close(static_cast<std::uint16_t>(proto::CloseCode::kLeft), "left");
}

template <class Stream>
void AvatarSession<Stream>::on_message(proto::PoseMessage& m, double now) {
  if (!slot_) {
    state_.metrics().poses_rejected.add("not_joined");
    send_error(proto::ErrorCode::kNotJoined, "join first");
    return;
  }
  handle_check(guard_.check_decoded(m, now), m);
}

template <class Stream>
void AvatarSession<Stream>::on_message(proto::PingMessage& m, double) {
  proto::PongMessage pong;
  pong.client_time_s = m.client_time_s;
  pong.server_time_s = state_.hub().server_time_s();
  queue_control(std::make_shared<const std::string>(proto::to_text(pong)));
}

template <class Stream>
void AvatarSession<Stream>::send_error(proto::ErrorCode code, std::string_view message) {
  // At most one error of each code per second (protocol.md §6): a flood of bad input must not
  // become a flood of output.
  const auto now = SteadyClock::now();
  auto& last = last_error_[static_cast<std::size_t>(code) % last_error_.size()];
  if (last != SteadyClock::time_point{} && now - last < std::chrono::seconds(1)) {
    return;
  }
  last = now;
  proto::ErrorMessage e;
  e.code = code;
  e.message = std::string(message.substr(0, proto::kMaxErrorMessageBytes));
  queue_control(std::make_shared<const std::string>(proto::to_text(e)));
}

}  // namespace embody::server
