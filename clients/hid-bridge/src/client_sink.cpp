#include "client_sink.h"

#include <type_traits>

namespace embody::hid_bridge {

void ClientSink::send_pose(const proto::PoseMessage& pose) noexcept {
  try {
    proto::PoseMessage p = pose;
    p.client_time_s = 0.0;  // the client stamps its own clock and seq
    client_.send_pose(p);
  } catch (...) {
    // Out of memory while queueing: drop this pose; the next one follows in 1/rate s.
  }
}

void ClientSink::pump() {
  events_.clear();
  client_.poll(events_);
  for (const client::Event& e : events_) {
    std::visit(
        [](const auto& ev) {
          using T = std::decay_t<decltype(ev)>;
          if constexpr (std::is_same_v<T, proto::WelcomeMessage>) {
            std::fprintf(stderr, "hid-bridge: joined room %s as avatar %u\n", ev.room.c_str(),
                         static_cast<unsigned>(ev.avatar_id));
          } else if constexpr (std::is_same_v<T, client::Disconnected>) {
            std::fprintf(stderr, "hid-bridge: server connection closed (%u %s)%s\n",
                         static_cast<unsigned>(ev.close.code), ev.close.reason.c_str(),
                         ev.will_retry ? "; reconnecting" : "");
          } else if constexpr (std::is_same_v<T, proto::ErrorMessage>) {
            std::fprintf(stderr, "hid-bridge: server error %.*s: %s\n",
                         static_cast<int>(proto::to_string(ev.code).size()),
                         proto::to_string(ev.code).data(), ev.message.c_str());
          }
        },
        e);
  }
  events_.clear();
  const client::ClientState s = client_.state();
  if (s != last_state_) {
    const std::string_view name = client::to_string(s);
    std::fprintf(stderr, "hid-bridge: server connection %.*s\n", static_cast<int>(name.size()),
                 name.data());
    last_state_ = s;
  }
}

}  // namespace embody::hid_bridge
