#include "sim/hub.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <nlohmann/json.hpp>

#include "embody/core/body_solver.h"
#include "embody/core/skeleton.h"
#include "embody/proto/binary.h"
#include "embody/proto/text.h"
#include "sim/convert.h"
#include "sim/log.h"
#include "sim/recording.h"

namespace embody::server {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

bool finite_in_range(const proto::Vec3& v) {
  const float lim = static_cast<float>(proto::kMaxPositionAbsM);
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::fabs(v.x) <= lim &&
         std::fabs(v.y) <= lim && std::fabs(v.z) <= lim;
}

bool encodable(const proto::AvatarState& s) {
  if (!finite_in_range(s.root_position_ws))
    return false;
  for (const auto& q : s.rotations_ls) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w)) {
      return false;
    }
    if (q.x == 0.f && q.y == 0.f && q.z == 0.f && q.w == 0.f)
      return false;
  }
  return true;
}

std::string safe_file_part(std::string_view room) {
  std::string out;
  for (char c : room) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_';
    out.push_back(ok ? c : '_');
  }
  return out;
}

}  // namespace

// ---- Solver workers ------------------------------------------------------------------------

class Hub::Workers {
 public:
  explicit Workers(int extra_threads) {
    for (int i = 0; i < extra_threads; ++i)
      threads_.emplace_back([this] { loop(); });
  }
  ~Workers() {
    {
      std::lock_guard lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_)
      t.join();
  }
  std::size_t size() const { return threads_.size(); }

  /// Runs fn(0..count-1) on the workers and the calling thread; returns when all are done.
  void run(std::size_t count, const std::function<void(std::size_t)>& fn) {
    {
      std::lock_guard lock(mutex_);
      fn_ = &fn;
      count_ = count;
      next_.store(0);
      active_ = static_cast<int>(threads_.size());
      ++generation_;
    }
    wake_.notify_all();
    drain(fn, count);
    std::unique_lock lock(mutex_);
    done_.wait(lock, [this] { return active_ == 0; });
    fn_ = nullptr;
  }

 private:
  void drain(const std::function<void(std::size_t)>& fn, std::size_t count) {
    for (;;) {
      const std::size_t i = next_.fetch_add(1);
      if (i >= count)
        return;
      fn(i);
    }
  }
  void loop() {
    std::uint64_t seen = 0;
    for (;;) {
      const std::function<void(std::size_t)>* fn = nullptr;
      std::size_t count = 0;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return quit_ || generation_ != seen; });
        if (quit_)
          return;
        seen = generation_;
        fn = fn_;
        count = count_;
      }
      drain(*fn, count);
      std::lock_guard lock(mutex_);
      if (--active_ == 0)
        done_.notify_one();
    }
  }

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::uint64_t generation_ = 0;
  bool quit_ = false;
  const std::function<void(std::size_t)>* fn_ = nullptr;
  std::size_t count_ = 0;
  std::atomic<std::size_t> next_{0};
  int active_ = 0;
};

// ---- State ---------------------------------------------------------------------------------

struct Hub::Avatar {
  std::shared_ptr<AvatarSlot> slot;
  std::weak_ptr<MemberSink> sink;
  std::uint16_t id = 0;
  std::string name;
  proto::BodyProfile profile;
  core::BodySolver solver;
  core::SolveOutput out;
  core::TrackingInput input;
  bool has_input = false;
  bool solved = false;
  bool needs_calibration = true;
  std::uint32_t last_seq = 0;
};

struct Hub::Room {
  std::string name;
  std::vector<std::unique_ptr<Avatar>> avatars;
  std::vector<proto::AvatarState> states;
  SharedBytes frame;
  RecordWriter recorder;
  std::vector<std::pair<std::uint16_t, SharedText>> updates;  // control to broadcast after solve
  double solve_s = 0.0;
};

struct Hub::Command {
  enum class Kind : std::uint8_t { kJoin, kLeave, kCalibrate } kind = Kind::kJoin;
  std::shared_ptr<AvatarSlot> slot;
  std::weak_ptr<MemberSink> sink;
  JoinRequest request;
  proto::CalibrateMessage calibrate;
};

Hub::Hub(const HubOptions& options, Metrics& metrics)
    : options_(options), metrics_(metrics), period_s_(1.0 / options.tick_hz) {
  start_ns_ = now_ns();
  if (options_.solve_threads > 1)
    workers_ = std::make_unique<Workers>(options_.solve_threads - 1);
}

Hub::~Hub() {
  stop();
}

double Hub::server_time_s() const {
  return static_cast<double>(now_ns() - start_ns_) * 1e-9;
}

// ---- Network-thread API --------------------------------------------------------------------

JoinError Hub::join(const JoinRequest& request, std::weak_ptr<MemberSink> sink,
                    std::shared_ptr<AvatarSlot>& out) {
  std::uint16_t id = 0;
  {
    std::lock_guard lock(dir_mutex_);
    auto it = directory_.find(request.room);
    if (it == directory_.end()) {
      if (static_cast<int>(directory_.size()) >= options_.max_rooms)
        return JoinError::kTooManyRooms;
      it = directory_.emplace(request.room, DirRoom{}).first;
      metrics_.rooms.fetch_add(1);
    }
    DirRoom& room = it->second;
    if (static_cast<int>(room.members.size()) >= options_.max_room_size) {
      if (room.members.empty())
        directory_.erase(it);
      return JoinError::kRoomFull;
    }
    // Ids are 1..65535, unique in the room while connected; the allocator walks forward so a
    // departed id is not reused at once (late frames cannot be confused with a newcomer).
    do {
      id = room.next_id;
      room.next_id = static_cast<std::uint16_t>(room.next_id == 65535 ? 1 : room.next_id + 1);
    } while (room.members.count(id) != 0);
    room.members.emplace(id, request.name);
    metrics_.avatars.fetch_add(1);
  }
  out = std::make_shared<AvatarSlot>(request.room, id);
  Command c;
  c.kind = Command::Kind::kJoin;
  c.slot = out;
  c.sink = std::move(sink);
  c.request = request;
  enqueue(std::move(c));
  return JoinError::kNone;
}

std::shared_ptr<AvatarSlot> Hub::join_with_id(const JoinRequest& request, std::uint16_t avatar_id) {
  {
    std::lock_guard lock(dir_mutex_);
    auto& room = directory_[request.room];
    room.members[avatar_id] = request.name;
  }
  auto slot = std::make_shared<AvatarSlot>(request.room, avatar_id);
  Command c;
  c.kind = Command::Kind::kJoin;
  c.slot = slot;
  c.request = request;
  enqueue(std::move(c));
  return slot;
}

void Hub::leave(const std::shared_ptr<AvatarSlot>& slot) {
  if (!slot)
    return;
  {
    std::lock_guard lock(dir_mutex_);
    auto it = directory_.find(slot->room());
    if (it != directory_.end() && it->second.members.erase(slot->avatar_id()) > 0) {
      metrics_.avatars.fetch_sub(1);
      if (it->second.members.empty()) {
        directory_.erase(it);
        metrics_.rooms.fetch_sub(1);
      }
    }
  }
  Command c;
  c.kind = Command::Kind::kLeave;
  c.slot = slot;
  enqueue(std::move(c));
}

void Hub::calibrate(const std::shared_ptr<AvatarSlot>& slot, const proto::CalibrateMessage& m) {
  if (!slot)
    return;
  Command c;
  c.kind = Command::Kind::kCalibrate;
  c.slot = slot;
  c.calibrate = m;
  enqueue(std::move(c));
}

void Hub::enqueue(Command&& c) {
  std::lock_guard lock(cmd_mutex_);
  commands_.push_back(std::move(c));
}

std::string Hub::rooms_json() const {
  nlohmann::json rooms = nlohmann::json::array();
  std::size_t avatars = 0;
  {
    std::lock_guard lock(dir_mutex_);
    for (const auto& [name, room] : directory_) {
      nlohmann::json members = nlohmann::json::array();
      for (const auto& [id, display] : room.members) {
        members.push_back({{"id", id}, {"name", display}});
      }
      avatars += room.members.size();
      rooms.push_back(
          {{"room", name}, {"avatar_count", room.members.size()}, {"avatars", members}});
    }
  }
  nlohmann::json doc = {{"tick_rate_hz", options_.tick_hz},
                        {"room_count", rooms.size()},
                        {"avatar_count", avatars},
                        {"max_room_size", options_.max_room_size},
                        {"rooms", rooms}};
  return doc.dump();
}

void Hub::set_pre_tick(std::function<void(std::uint64_t, double)> hook) {
  pre_tick_ = std::move(hook);
}

void Hub::set_frame_fanout(FrameFanout* fanout) {
  fanout_ = fanout;
}

void Hub::set_frame_observer(
    std::function<void(const std::string&, std::uint64_t, const SharedBytes&)> fn) {
  frame_observer_ = std::move(fn);
}

// ---- Lifecycle -----------------------------------------------------------------------------

void Hub::start() {
  if (running_.exchange(true))
    return;
  stop_requested_ = false;
  tick_thread_ = std::thread([this] { tick_loop(); });
}

void Hub::stop() {
  if (running_.load()) {
    {
      std::lock_guard lock(stop_mutex_);
      stop_requested_ = true;
    }
    stop_cv_.notify_all();
    if (tick_thread_.joinable())
      tick_thread_.join();
    running_ = false;
  }
  for (auto& [name, room] : rooms_)
    room->recorder.close();
}

void Hub::tick_loop() {
  // Tick k is due at start + k·period: the schedule is computed from the start, never accumulated,
  // so it does not drift. After an overrun, missed slots are skipped (counted) to stay on the grid.
  const auto period =
      std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(period_s_ * 1e9)));
  const auto start = Clock::now();
  start_ns_ =
      std::chrono::duration_cast<std::chrono::nanoseconds>(start.time_since_epoch()).count();
  std::uint64_t k = 0;
  Log(LogLevel::kInfo, "tick_started")
      .kv("tick_hz", options_.tick_hz)
      .kv("solve_threads", options_.solve_threads);
  for (;;) {
    const auto due = start + period * static_cast<std::int64_t>(k);
    {
      std::unique_lock lock(stop_mutex_);
      if (stop_cv_.wait_until(lock, due, [this] { return stop_requested_.load(); }))
        break;
    }
    const auto began = Clock::now();
    metrics_.tick_jitter.observe(std::chrono::duration<double>(began - due).count());
    run_tick(k);
    const auto ended = Clock::now();
    const auto work = ended - began;
    metrics_.tick_duration.observe(std::chrono::duration<double>(work).count());
    if (work > period)
      metrics_.tick_overruns.fetch_add(1, std::memory_order_relaxed);
    ++k;
    const auto next_due = start + period * static_cast<std::int64_t>(k);
    if (ended >= next_due) {
      const auto behind = static_cast<std::uint64_t>((ended - start) / period) + 1;
      metrics_.ticks_skipped.fetch_add(behind - k, std::memory_order_relaxed);
      k = behind;
    }
  }
  Log(LogLevel::kInfo, "tick_stopped").kv("ticks", metrics_.ticks.load());
}

// ---- The tick ------------------------------------------------------------------------------

void Hub::run_tick(std::uint64_t tick) {
  metrics_.ticks.fetch_add(1, std::memory_order_relaxed);
  if (pre_tick_)
    pre_tick_(tick, static_cast<double>(tick) * period_s_);
  apply_commands(tick);

  room_list_.clear();
  std::size_t avatar_total = 0;
  for (auto& [name, room] : rooms_) {
    room_list_.push_back(room.get());
    avatar_total += room->avatars.size();
  }
  const auto solve_begin = Clock::now();
  if (workers_ && room_list_.size() > 1 &&
      static_cast<int>(avatar_total) >= options_.parallel_min_avatars) {
    const std::function<void(std::size_t)> fn = [&](std::size_t i) {
      solve_room(*room_list_[i], tick);
    };
    workers_->run(room_list_.size(), fn);
  } else {
    for (Room* room : room_list_)
      solve_room(*room, tick);
  }
  metrics_.solve_duration.observe(
      std::chrono::duration<double>(Clock::now() - solve_begin).count());

  // Members already have their frames (each room hands off as soon as it is encoded, see
  // solve_room); observers see them here, in room order, on the tick thread.
  if (frame_observer_) {
    for (Room* room : room_list_) {
      if (room->frame)
        frame_observer_(room->name, tick, room->frame);
    }
  }
}

void Hub::apply_commands(std::uint64_t tick) {
  {
    std::lock_guard lock(cmd_mutex_);
    draining_.swap(commands_);
  }
  for (Command& c : draining_) {
    switch (c.kind) {
      case Command::Kind::kJoin:
        apply_join(c, tick);
        break;
      case Command::Kind::kLeave:
        apply_leave(c, tick);
        break;
      case Command::Kind::kCalibrate:
        apply_calibrate(c, tick);
        break;
    }
  }
  draining_.clear();
}

proto::AvatarInfo Hub::info_of(const Avatar& a) const {
  proto::AvatarInfo info;
  info.id = a.id;
  info.name = a.name;
  info.profile = a.profile;
  std::array<glm::vec3, core::kJointCount> offsets{};
  if (a.solver.calibrated()) {
    const auto src = a.solver.rest_offsets_ls();
    std::copy(src.begin(), src.end(), offsets.begin());
    info.eyes = to_proto(a.solver.eye_offset_head_ls());
  } else {
    const core::Sex sex = to_core(a.profile.sex);
    const float height = a.profile.height_m.value_or(sex == core::Sex::male ? 1.741f : 1.735f);
    core::humanoid_rest_offsets(sex, height, core::default_proportions(sex), offsets);
  }
  for (std::size_t i = 0; i < core::kJointCount; ++i) {
    info.skeleton.rest_offsets_ls[i] = to_proto(offsets[i]);
  }
  return info;
}

void Hub::broadcast(Room& room, const SharedText& text, const Avatar* except) {
  if (!text || text->empty())
    return;
  for (auto& a : room.avatars) {
    if (a.get() == except)
      continue;
    if (auto sink = a->sink.lock())
      sink->send_control(text);
  }
}

void Hub::apply_join(Command& c, std::uint64_t tick) {
  auto it = rooms_.find(c.slot->room());
  if (it == rooms_.end()) {
    auto room = std::make_unique<Room>();
    room->name = c.slot->room();
    room->states.reserve(static_cast<std::size_t>(options_.max_room_size));
    if (!options_.record_dir.empty()) {
      const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
      const std::string path = options_.record_dir + "/" + safe_file_part(room->name) + "-" +
                               std::to_string(ms) + ".embrec";
      if (room->recorder.open(path, room->name, options_.tick_hz)) {
        Log(LogLevel::kInfo, "recording").kv("room", room->name).kv("file", path);
      } else {
        Log(LogLevel::kError, "recording_failed").kv("room", room->name).kv("file", path);
      }
    }
    it = rooms_.emplace(room->name, std::move(room)).first;
    Log(LogLevel::kInfo, "room_created").kv("room", it->first);
  }
  Room& room = *it->second;
  auto avatar = std::make_unique<Avatar>();
  avatar->slot = c.slot;
  avatar->sink = c.sink;
  avatar->id = c.slot->avatar_id();
  avatar->name = c.request.name;
  avatar->profile = c.request.profile;
  if (room.recorder.is_open())
    room.recorder.join(tick, avatar->id, avatar->name, avatar->profile);
  const Avatar* newcomer = avatar.get();
  room.avatars.push_back(std::move(avatar));

  proto::WelcomeMessage welcome;
  welcome.avatar_id = newcomer->id;
  welcome.room = room.name;
  welcome.tick_rate_hz = static_cast<std::uint32_t>(options_.tick_hz);
  welcome.server_time_s = static_cast<double>(tick) * period_s_;
  for (const auto& a : room.avatars)
    welcome.avatars.push_back(info_of(*a));
  if (auto sink = newcomer->sink.lock()) {
    sink->send_control(std::make_shared<const std::string>(proto::to_text(welcome)));
  }
  proto::AvatarJoinedMessage joined;
  joined.avatar = info_of(*newcomer);
  broadcast(room, std::make_shared<const std::string>(proto::to_text(joined)), newcomer);
}

void Hub::apply_leave(Command& c, std::uint64_t tick) {
  auto it = rooms_.find(c.slot->room());
  if (it == rooms_.end())
    return;
  Room& room = *it->second;
  auto pos = std::find_if(room.avatars.begin(), room.avatars.end(),
                          [&](const auto& a) { return a->slot == c.slot; });
  if (pos == room.avatars.end())
    return;
  const std::uint16_t id = (*pos)->id;
  room.avatars.erase(pos);  // keeps the order of the others: frames stay deterministic
  if (room.recorder.is_open())
    room.recorder.leave(tick, id);
  proto::AvatarLeftMessage left;
  left.id = id;
  broadcast(room, std::make_shared<const std::string>(proto::to_text(left)), nullptr);
  if (room.avatars.empty()) {
    Log(LogLevel::kInfo, "room_closed").kv("room", room.name);
    rooms_.erase(it);
  }
}

void Hub::apply_calibrate(Command& c, std::uint64_t tick) {
  auto it = rooms_.find(c.slot->room());
  if (it == rooms_.end())
    return;
  Room& room = *it->second;
  for (auto& a : room.avatars) {
    if (a->slot != c.slot)
      continue;
    if (c.calibrate.sex)
      a->profile.sex = *c.calibrate.sex;
    if (c.calibrate.mass_kg)
      a->profile.mass_kg = *c.calibrate.mass_kg;
    if (c.calibrate.height_m)
      a->profile.height_m = *c.calibrate.height_m;
    a->needs_calibration = true;  // re-measured from the next HMD pose
    if (room.recorder.is_open())
      room.recorder.calibrate(tick, a->id, c.calibrate);
  }
}

void Hub::solve_room(Room& room, std::uint64_t tick) {
  const auto begin = Clock::now();
  const float dt_s = static_cast<float>(period_s_);
  room.states.clear();
  proto::PoseMessage pose;
  for (auto& ap : room.avatars) {
    Avatar& a = *ap;
    if (a.slot->take(pose)) {
      if (room.recorder.is_open())
        room.recorder.pose(tick, a.id, pose);
      a.input = to_tracking_input(pose);
      a.has_input = true;
      a.last_seq = pose.seq;
    }
    if (!a.has_input)
      continue;
    if (a.needs_calibration) {
      if ((a.input.valid_mask & core::kHmdValid) == 0)
        continue;
      const core::Sex sex = to_core(a.profile.sex);
      core::BodyProfile profile{
          sex, a.profile.mass_kg,
          a.profile.height_m.value_or(sex == core::Sex::male ? 1.741f : 1.735f)};
      core::SolverParams params = core::SolverParams::embody();
      core::CalibrationError err = a.solver.calibrate(profile, params, a.input);
      if (err == core::CalibrationError::height_out_of_range) {
        // Eye height implies an impossible stature (sitting, kneeling): keep the profile's height
        // and move the ground instead (the paper's §3.2 mode).
        params.calibration_mode = core::CalibrationMode::fixed_avatar_ground_offset;
        err = a.solver.calibrate(profile, params, a.input);
      }
      if (err != core::CalibrationError::ok)
        continue;
      a.needs_calibration = false;
      proto::AvatarUpdatedMessage updated;
      updated.avatar = info_of(a);
      room.updates.emplace_back(a.id, std::make_shared<const std::string>(proto::to_text(updated)));
    }
    if (a.solver.step(dt_s, a.input, a.out) != core::InputError::ok) {
      if (!a.solved)
        continue;  // keep the last good body
    } else {
      a.solved = true;
    }
    proto::AvatarState s;
    s.avatar_id = a.id;
    s.last_seq = a.last_seq;
    s.root_position_ws = to_proto(a.out.world[0].position);
    for (std::size_t j = 0; j < core::kJointCount; ++j) {
      s.rotations_ls[j] = to_proto(a.out.local[j].rotation);
    }
    bool moving = false;
    for (std::size_t f = 0; f < 2; ++f) {
      s.feet[f] = to_proto(a.out.feet[f].state);
      moving = moving || a.out.feet[f].state != core::FootState::planted;
    }
    if (moving)
      s.step_progress = std::array<float, 2>{a.out.feet[0].progress, a.out.feet[1].progress};
    if (options_.frame_debug)
      s.debug = proto::BalanceDebug{to_proto(a.out.com_ws), to_proto(a.out.cop_ws)};
    if (encodable(s))
      room.states.push_back(s);
  }
  proto::FrameHeader header;
  header.tick = static_cast<std::uint32_t>(tick);
  header.server_time_s = static_cast<double>(tick) * period_s_;
  auto buffer = std::make_shared<std::vector<std::uint8_t>>(proto::measure_frame(room.states));
  const proto::EncodeResult r = proto::encode_frame(header, room.states, *buffer);
  if (r.ok()) {
    buffer->resize(r.size);
    room.frame = std::move(buffer);
    if (room.recorder.is_open())
      room.recorder.frame(tick, *room.frame);
  } else {
    room.frame.reset();
    Log(LogLevel::kError, "frame_encode_failed")
        .kv("room", room.name)
        .kv("error", proto::to_string(r.error));
  }
  room.solve_s = std::chrono::duration<double>(Clock::now() - begin).count();
  // Hand-off right away (on this worker): control messages produced by the solve (calibrations)
  // first, then the room's one frame buffer to every member. Sinks only post to their strands, so
  // a room's members get their frame without waiting for the other rooms' solves. With a fan-out
  // (the network layer's), the whole room is one hand-off.
  for (auto& [id, text] : room.updates)
    broadcast(room, text, nullptr);
  room.updates.clear();
  if (!room.frame)
    return;
  if (fanout_ != nullptr) {
    auto out = std::make_shared<RoomFrame>();
    out->frame = room.frame;
    out->members.reserve(room.avatars.size());
    for (auto& a : room.avatars) {
      if (auto sink = a->sink.lock())
        out->members.push_back(std::move(sink));
    }
    if (!out->members.empty())
      fanout_->deliver(std::move(out));
    return;
  }
  for (auto& a : room.avatars) {
    if (auto sink = a->sink.lock())
      sink->send_frame(room.frame);
  }
}

}  // namespace embody::server
