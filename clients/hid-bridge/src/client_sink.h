// The PoseSink that streams to embody-server through the C++ client library (embody::client).
// The library reconnects with backoff when the server goes away and rejoins when it is back; the
// bridge keeps producing poses meanwhile (they are dropped until the join, then flow again).
#pragma once

#include <cstdio>
#include <vector>

#include "embody/client/client.h"
#include "embody/hid_bridge/pose_sink.h"

namespace embody::hid_bridge {

class ClientSink final : public PoseSink {
 public:
  explicit ClientSink(client::ClientOptions options) : client_(std::move(options)) {}
  void start() { client_.start(); }
  void stop() { client_.stop(); }

  void send_pose(const proto::PoseMessage& pose) noexcept override;
  // Drains the client's events (frames are not needed by the bridge) and logs connection changes.
  void pump();
  client::Client& client() { return client_; }

 private:
  client::Client client_;
  std::vector<client::Event> events_;
  client::ClientState last_state_ = client::ClientState::kStopped;
};

}  // namespace embody::hid_bridge
