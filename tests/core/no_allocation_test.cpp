// BodySolver::step never allocates: the global operator new of this test binary counts calls.
#include <atomic>
#include <cstdlib>
#include <new>

#include <embody_test_matchers.h>

#include "core_test_util.h"
#include "match_test_util.h"

// The replacement operators below pair malloc with free, which GCC's inliner cannot see through.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

namespace {
std::atomic<long> g_allocations{0};  // test-only instrumentation, not part of core/
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) {
    return p;
  }
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace embody::core {
namespace {

// 2,000 ticks of walking, turning and losing the controllers; returns the step events seen and
// adds a failure when any tick allocates.
int walk_counting_allocations(BodySolver& solver) {
  SolveOutput out;
  const long before = g_allocations.load();
  int events = 0;
  for (int tick = 0; tick < 2000; ++tick) {
    const float t = float(tick) / 60.f;
    TrackingInput in = test::standing_input(0.5f * std::sin(0.5f * t), -0.5f * t, 0.3f * t);
    in.valid_mask = tick % 500 > 480 ? kHmdValid : kAllValid;
    EXPECT_EQ(solver.step(1.f / 60.f, in, out), InputError::ok);
    events += out.event_count;
  }
  EXPECT_EQ(g_allocations.load(), before);
  return events;
}

TEST(NoAllocation, StepNeverAllocatesAcrossWalkingTurningAndTrackingLoss) {
  BodySolver solver;
  ASSERT_EQ(solver.calibrate(BodyProfile{}, SolverParams::embody(), test::standing_input()),
            CalibrationError::ok);
  const int events = walk_counting_allocations(solver);
  EXPECT_GT(events, 10);
}

TEST(NoAllocation, TheMatchGaitNeverAllocatesEither) {
  const MotionDatabaseStorage storage = test::synthetic_database();
  const MotionDatabase db = storage.view();
  BodySolver solver;
  solver.set_motion_database(&db);
  ASSERT_EQ(solver.calibrate(BodyProfile{}, SolverParams::match(), test::standing_input()),
            CalibrationError::ok);
  const int events = walk_counting_allocations(solver);
  EXPECT_GT(solver.match_gait().searches(), 100u);
  EXPECT_GT(events, 10);
}

}  // namespace
}  // namespace embody::core
