// The hub's membership: the seat directory, join / leave / calibrate from network threads (queued
// as commands) and their application on the tick thread, the rooms listing. The tick itself:
// hub_tick.cpp; the shared private state: hub_state.h.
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
#include "sim/hub_state.h"
#include "sim/log.h"
#include "sim/recording.h"

namespace embody::server {
namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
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
      if (room.members.empty()) {  // created just now (only a max_room_size of 0 gets here)
        directory_.erase(it);
        metrics_.rooms.fetch_sub(1);
      }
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

std::string Hub::rooms_json(std::optional<std::string_view> only_room) const {
  nlohmann::json rooms = nlohmann::json::array();
  std::size_t avatars = 0;
  {
    std::lock_guard lock(dir_mutex_);
    for (const auto& [name, room] : directory_) {
      if (only_room && name != *only_room)
        continue;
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
                        {"gait", options_.motion_database != nullptr ? "match" : "rules"},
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
  info.avatar = a.avatar;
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
  avatar->avatar = c.request.avatar;
  avatar->profile = c.request.profile;
  if (room.recorder.is_open())
    room.recorder.join(tick, avatar->id, avatar->name, avatar->profile, avatar->avatar);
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
    if (c.calibrate.proportions)
      a->proportions = *c.calibrate.proportions;  // proto::valid: the decoder checked them
    a->needs_calibration = true;                  // re-measured from the next HMD pose
    if (room.recorder.is_open())
      room.recorder.calibrate(tick, a->id, c.calibrate);
  }
}

}  // namespace embody::server
