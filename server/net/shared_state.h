// What every connection of one server shares (Beast chat-multi's shared_state): the
// configuration, the hub and metrics, the token verifier and static files, the registry of open
// WebSocket sessions (shutdown closes them all; one connection per token user) and the
// shutting-down flag. Thread-safe: any network thread may call any member.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "app/config.h"
#include "net/static_files.h"
#include "net/token.h"
#include "sim/hub.h"
#include "sim/metrics.h"

namespace embody::server {

/// What shutdown and the one-connection-per-user rule need of an open WebSocket session.
class ClosableSession {
 public:
  virtual ~ClosableSession() = default;
  /// Any thread: close with 1001 (going away).
  virtual void shutdown_close() = 0;
  /// Any thread: close with 4901 (the same token user joined on another connection).
  virtual void replaced_close() = 0;
};

class SharedState;

/// One accepted connection that has not joined yet, counted against --max-pending and
/// --max-pending-per-address (SharedState::admit_pending) until release() or destruction. Held by
/// the HTTP session, then by the WebSocket session until its join succeeds.
class PendingSlot {
 public:
  PendingSlot(SharedState& state, std::string address)
      : state_(state), address_(std::move(address)) {}
  ~PendingSlot() { release(); }
  PendingSlot(const PendingSlot&) = delete;
  PendingSlot& operator=(const PendingSlot&) = delete;
  void release();

 private:
  SharedState& state_;
  std::string address_;
  bool released_ = false;
};

class SharedState {
 public:
  /// Keeps references to `config`, `hub` and `metrics`: they must outlive this.
  SharedState(const Config& config, Hub& hub, Metrics& metrics);
  SharedState(const SharedState&) = delete;
  SharedState& operator=(const SharedState&) = delete;

  const Config& config() const { return config_; }
  Hub& hub() const { return hub_; }
  Metrics& metrics() const { return metrics_; }
  const TokenVerifier& tokens() const { return tokens_; }
  const StaticFiles& files() const { return files_; }

  /// Registers an accepted session; returns its id (from 1, never reused).
  std::uint64_t add_session(std::weak_ptr<ClosableSession> session);
  void remove_session(std::uint64_t id);
  std::size_t session_count() const;
  /// The sessions still alive, for shutdown to close outside the lock.
  std::vector<std::shared_ptr<ClosableSession>> live_sessions() const;

  /// One connection per token user (protocol.md §9): the session `session_id`, now joined as
  /// `user`, takes the user over; the one that had it (if still open) is returned, to be closed
  /// with 4901.
  std::shared_ptr<ClosableSession> take_user(const std::string& user, std::uint64_t session_id);
  /// Forgets `user` if `session_id` still holds it.
  void release_user(const std::string& user, std::uint64_t session_id);

  /// Counts a newly accepted connection from `address` as pending, or refuses it: null, with
  /// `refused` set to "pending_per_address" or "pending_total", when either cap is reached.
  std::unique_ptr<PendingSlot> admit_pending(const std::string& address, std::string_view& refused);
  std::size_t pending_count() const;

  /// --allowed-origin values when given (exact, or "*"), else loopback origins only.
  bool origin_allowed(std::string_view origin) const;

  bool shutting_down() const { return shutting_down_.load(); }
  /// Sets the flag; false when it was already set.
  bool begin_shutting_down() { return !shutting_down_.exchange(true); }

 private:
  const Config& config_;
  Hub& hub_;
  Metrics& metrics_;
  const TokenVerifier tokens_;
  const StaticFiles files_;
  mutable std::mutex mutex_;
  std::unordered_map<std::uint64_t, std::weak_ptr<ClosableSession>> sessions_;
  std::unordered_map<std::string, std::uint64_t> users_;  // token user -> the session holding it
  std::uint64_t next_session_id_ = 1;
  friend class PendingSlot;
  void release_pending(const std::string& address);
  std::unordered_map<std::string, int> pending_by_address_;  // under mutex_
  std::size_t pending_ = 0;                                  // under mutex_
  std::atomic<bool> shutting_down_{false};
};

}  // namespace embody::server
