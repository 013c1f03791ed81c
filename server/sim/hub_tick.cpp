// The hub's tick: the lifecycle of the tick thread, the fixed-rate schedule, and one tick's
// work (commands, inputs, solve, frames, hand-off). Membership and commands: hub.cpp.
#include <chrono>
#include <cmath>

#include "embody/proto/binary.h"
#include "embody/proto/text.h"
#include "sim/convert.h"
#include "sim/hub.h"
#include "sim/hub_state.h"
#include "sim/log.h"
#include "sim/proportions.h"

namespace embody::server {
namespace {

using Clock = std::chrono::steady_clock;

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

}  // namespace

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
      core::SolverParams params = options_.motion_database != nullptr
                                      ? core::SolverParams::match()
                                      : core::SolverParams::embody();
      a.solver.set_motion_database(options_.motion_database);
      // Spread the avatars' searches over the ticks of a search interval (a search costs several
      // ticks' worth of an avatar's solve; in step they would overrun the tick together).
      a.solver.set_match_search_phase(core::match_search_phase(
          a.id, params.match_search_interval_s, 1.f / static_cast<float>(options_.tick_hz)));
      // The user's own humanoid when a calibrate gave its proportions, else the default one.
      const auto calibrate = [&] {
        return a.proportions ? a.solver.calibrate(
                                   profile, params, a.input,
                                   to_solver_proportions(*a.proportions, params.eye_height_ratio))
                             : a.solver.calibrate(profile, params, a.input);
      };
      core::CalibrationError err = calibrate();
      if (err == core::CalibrationError::height_out_of_range) {
        // Eye height implies an impossible stature (sitting, kneeling): keep the profile's height
        // and move the ground instead (the paper's §3.2 mode).
        params.calibration_mode = core::CalibrationMode::fixed_avatar_ground_offset;
        err = calibrate();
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
