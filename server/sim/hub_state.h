// The hub's private state, declared in hub.h and defined here so that the membership half
// (hub.cpp) and the tick (hub_tick.cpp) share it: the solver worker pool, the tick thread's
// rooms and avatars, and the commands network threads queue. Only those two files include it.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "embody/core/body_solver.h"
#include "embody/core/skeleton.h"
#include "sim/hub.h"
#include "sim/recording.h"

namespace embody::server {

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
  std::optional<std::string> avatar;  // the model its join named, relayed (display only)
  proto::BodyProfile profile;
  // The humanoid the user wears, from its last calibrate that had them; none: the default humanoid.
  std::optional<proto::Proportions> proportions;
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

}  // namespace embody::server
