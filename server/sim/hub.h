// The simulation: rooms, the fixed-tick loop and frame building. No Boost, no sockets: the network
// layer talks to it through MemberSink (frames and control messages out) and AvatarSlot (the latest
// accepted pose in). Threads:
//   - network threads call join / leave / calibrate (queued as commands) and AvatarSlot::post;
//   - the tick thread owns every room, drains the commands at the start of each tick, takes the
//     latest pose of every avatar, solves all avatars (on solve_threads threads when it pays),
//     encodes each room's frame once and hands the same buffer to every member's sink.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "embody/core/motion_database.h"
#include "embody/proto/messages.h"
#include "sim/metrics.h"

namespace embody::server {

using SharedBytes = std::shared_ptr<const std::vector<std::uint8_t>>;
using SharedText = std::shared_ptr<const std::string>;

/// The network side of one member. Called on the tick thread or a solve worker: implementations
/// must not block (post to the connection's network thread and return).
class MemberSink {
 public:
  virtual ~MemberSink() = default;
  /// The room's frame of this tick; the same buffer goes to every member. May be dropped when an
  /// older frame is still unsent (the newer replaces it).
  virtual void send_frame(const SharedBytes& frame) = 0;
  /// A JSON control message (welcome, avatar_joined, ...). Never dropped.
  virtual void send_control(const SharedText& text) = 0;

  /// No lane: a FrameFanout hands this sink its frame through send_frame.
  static constexpr std::size_t kNoLane = static_cast<std::size_t>(-1);
  /// The delivery lane that owns this sink (in the server: the index of its network thread), so a
  /// FrameFanout can group a room's members by lane without knowing the sinks' types.
  virtual std::size_t lane() const { return kNoLane; }
  /// Queues the frame directly. A FrameFanout calls it only while running on lane(); sinks
  /// without a lane never get it.
  virtual void send_frame_on_lane(const SharedBytes& frame) { send_frame(frame); }
};

/// One room's frame of one tick and the members it goes to (their sinks, alive when the frame was
/// built, in room order). Immutable once handed to a FrameFanout; shared by every thread that
/// delivers it.
struct RoomFrame {
  SharedBytes frame;
  std::vector<std::shared_ptr<MemberSink>> members;
};

/// Delivers each room's frame to its members in one step per room. Without one, the hub calls
/// every member's MemberSink::send_frame itself. The network layer installs one so that a room
/// costs it one cross-thread post per tick instead of one per member (docs/performance.md).
/// Called once per room per tick on the tick thread or a solve worker: must not block.
class FrameFanout {
 public:
  virtual ~FrameFanout() = default;
  virtual void deliver(std::shared_ptr<const RoomFrame> room) = 0;
};

/// One avatar's input mailbox: the latest accepted pose, written by its connection, taken by the
/// tick. A connection only ever holds its own slot: identity is the server's.
class AvatarSlot {
 public:
  AvatarSlot(std::string room, std::uint16_t avatar_id) : room_(std::move(room)), id_(avatar_id) {}
  void post(const proto::PoseMessage& pose) {
    std::lock_guard lock(mutex_);
    latest_ = pose;
    fresh_ = true;
  }
  /// True (and `out` set) when a pose arrived since the last take.
  bool take(proto::PoseMessage& out) {
    std::lock_guard lock(mutex_);
    if (!fresh_)
      return false;
    out = latest_;
    fresh_ = false;
    return true;
  }
  const std::string& room() const { return room_; }
  std::uint16_t avatar_id() const { return id_; }

 private:
  std::mutex mutex_;
  proto::PoseMessage latest_{};
  bool fresh_ = false;
  const std::string room_;
  const std::uint16_t id_;
};

struct HubOptions {
  int tick_hz = 60;
  int solve_threads = 2;
  int max_rooms = 1024;
  int max_room_size = 32;
  std::string record_dir;         ///< non-empty: each room's input stream is recorded there
  int parallel_min_avatars = 32;  ///< below this the tick thread solves alone
  /// Put each avatar's centre of mass and centre of pressure in frames (+14 bytes per avatar;
  /// docs/protocol.md) for the viewers' debug overlay.
  bool frame_debug = false;
  /// The match gait's database (docs/motion-matching.md): shared read-only by every avatar, it
  /// must outlive the hub. Null: avatars run the rule gait (SolverParams::embody()).
  const core::MotionDatabase* motion_database = nullptr;
};

enum class JoinError : std::uint8_t { kNone = 0, kRoomFull, kTooManyRooms };

struct JoinRequest {
  std::string room;
  std::string name;
  proto::BodyProfile profile;
  /// The avatar model the join named (display only: relayed in avatar entries, never fetched).
  std::optional<std::string> avatar = std::nullopt;
};

class Hub {
 public:
  Hub(const HubOptions& options, Metrics& metrics);
  ~Hub();
  Hub(const Hub&) = delete;
  Hub& operator=(const Hub&) = delete;

  // ---- Any thread ----
  /// Admits a member (seat and avatar id are taken now); the welcome follows on the next tick.
  /// `sink` may be empty (bots).
  JoinError join(const JoinRequest& request, std::weak_ptr<MemberSink> sink,
                 std::shared_ptr<AvatarSlot>& out);
  void leave(const std::shared_ptr<AvatarSlot>& slot);
  void calibrate(const std::shared_ptr<AvatarSlot>& slot, const proto::CalibrateMessage& message);
  /// Seconds since the hub started (frames use tick / tick_hz, which tracks this).
  double server_time_s() const;
  int tick_hz() const { return options_.tick_hz; }
  bool running() const { return running_.load(); }
  /// `{"rooms":[{"room":..,"avatars":[{"id":..,"name":..}]}], ...}`; with `only_room` given, the
  /// counts and the list cover that room alone (an empty list when it has no members).
  std::string rooms_json(std::optional<std::string_view> only_room = std::nullopt) const;

  // ---- Lifecycle ----
  void start();  ///< spawns the tick thread (and solver workers)
  void stop();   ///< joins them; closes recordings

  // ---- Tick thread hooks (set before start) ----
  /// Runs at the start of every tick, before inputs are taken (the demo bots post here).
  void set_pre_tick(std::function<void(std::uint64_t tick, double time_s)> hook);
  /// Hands every room's frame to `fanout` instead of calling each member's send_frame. Must
  /// outlive the tick (stop() first); nullptr restores per-member delivery.
  void set_frame_fanout(FrameFanout* fanout);
  /// Sees every frame built (replay verification, tests).
  void set_frame_observer(
      std::function<void(const std::string& room, std::uint64_t tick, const SharedBytes&)> fn);

  // ---- Offline use (replay and tests): drive ticks without the clock ----
  /// Joins with a given avatar id (replay); bypasses the directory's allocator.
  std::shared_ptr<AvatarSlot> join_with_id(const JoinRequest& request, std::uint16_t avatar_id);
  /// Runs one tick now (commands, inputs, solve, frames) as the tick thread would.
  void run_tick(std::uint64_t tick);

 private:
  struct Room;
  struct Avatar;
  struct Command;
  class Workers;

  void tick_loop();
  void apply_commands(std::uint64_t tick);
  void apply_join(Command& c, std::uint64_t tick);
  void apply_leave(Command& c, std::uint64_t tick);
  void apply_calibrate(Command& c, std::uint64_t tick);
  void solve_room(Room& room, std::uint64_t tick);
  void broadcast(Room& room, const SharedText& text, const Avatar* except);
  proto::AvatarInfo info_of(const Avatar& a) const;
  void enqueue(Command&& c);

  HubOptions options_;
  Metrics& metrics_;
  const double period_s_;
  std::int64_t start_ns_ = 0;

  // Directory of seats, shared by network threads (mutex).
  struct DirRoom {
    std::map<std::uint16_t, std::string> members;  // id -> display name
    std::uint16_t next_id = 1;
  };
  mutable std::mutex dir_mutex_;
  std::map<std::string, DirRoom, std::less<>> directory_;

  // Commands from network threads to the tick thread.
  std::mutex cmd_mutex_;
  std::vector<Command> commands_;
  std::vector<Command> draining_;

  // Tick-thread state.
  std::map<std::string, std::unique_ptr<Room>, std::less<>> rooms_;
  std::vector<Room*> room_list_;  // scratch, rebuilt per tick
  std::function<void(std::uint64_t, double)> pre_tick_;
  std::function<void(const std::string&, std::uint64_t, const SharedBytes&)> frame_observer_;
  std::unique_ptr<Workers> workers_;
  FrameFanout* fanout_ = nullptr;

  std::atomic<bool> running_{false};
  std::atomic<bool> stop_requested_{false};
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  std::thread tick_thread_;
};

}  // namespace embody::server
