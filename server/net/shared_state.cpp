#include "net/shared_state.h"

#include "net/request.h"

namespace embody::server {

SharedState::SharedState(const Config& config, Hub& hub, Metrics& metrics)
    : config_(config),
      hub_(hub),
      metrics_(metrics),
      tokens_(config.token_secret),
      files_(config.web_root) {}

std::uint64_t SharedState::add_session(std::weak_ptr<ClosableSession> session) {
  std::lock_guard lock(mutex_);
  const std::uint64_t id = next_session_id_++;
  sessions_.emplace(id, std::move(session));
  return id;
}

void SharedState::remove_session(std::uint64_t id) {
  std::lock_guard lock(mutex_);
  sessions_.erase(id);
}

std::size_t SharedState::session_count() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

std::vector<std::shared_ptr<ClosableSession>> SharedState::live_sessions() const {
  std::vector<std::shared_ptr<ClosableSession>> live;
  std::lock_guard lock(mutex_);
  for (const auto& [id, weak] : sessions_) {
    if (auto s = weak.lock())
      live.push_back(std::move(s));
  }
  return live;
}

std::shared_ptr<ClosableSession> SharedState::take_user(const std::string& user,
                                                        std::uint64_t session_id) {
  std::lock_guard lock(mutex_);
  auto [it, inserted] = users_.try_emplace(user, session_id);
  if (inserted || it->second == session_id)
    return nullptr;
  const std::uint64_t previous = it->second;
  it->second = session_id;
  const auto s = sessions_.find(previous);
  return s == sessions_.end() ? nullptr : s->second.lock();
}

void SharedState::release_user(const std::string& user, std::uint64_t session_id) {
  std::lock_guard lock(mutex_);
  const auto it = users_.find(user);
  if (it != users_.end() && it->second == session_id)
    users_.erase(it);
}

void PendingSlot::release() {
  if (released_)
    return;
  released_ = true;
  state_.release_pending(address_);
}

std::unique_ptr<PendingSlot> SharedState::admit_pending(const std::string& address,
                                                        std::string_view& refused) {
  {
    std::lock_guard lock(mutex_);
    if (pending_ >= static_cast<std::size_t>(config_.max_pending)) {
      refused = "pending_total";
      return nullptr;
    }
    int& from_address = pending_by_address_[address];
    if (from_address >= config_.max_pending_per_address) {
      refused = "pending_per_address";
      return nullptr;
    }
    ++from_address;
    ++pending_;
  }
  metrics_.pending_connections.fetch_add(1, std::memory_order_relaxed);
  return std::make_unique<PendingSlot>(*this, address);
}

void SharedState::release_pending(const std::string& address) {
  {
    std::lock_guard lock(mutex_);
    const auto it = pending_by_address_.find(address);
    if (it != pending_by_address_.end() && --it->second <= 0)
      pending_by_address_.erase(it);
    --pending_;
  }
  metrics_.pending_connections.fetch_sub(1, std::memory_order_relaxed);
}

std::size_t SharedState::pending_count() const {
  std::lock_guard lock(mutex_);
  return pending_;
}

bool SharedState::origin_allowed(std::string_view origin) const {
  if (config_.allowed_origins.empty())
    return is_loopback_origin(origin);
  for (const auto& o : config_.allowed_origins) {
    if (o == origin || o == "*")
      return true;
  }
  return false;
}

}  // namespace embody::server
