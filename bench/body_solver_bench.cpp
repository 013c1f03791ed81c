// Google Benchmark of the whole per-avatar tick (BodySolver::step) over a scripted session, for 1,
// 64 and 4,096 avatars. Reports ns_per_avatar_tick. bench/README.md has the figures.
#include <vector>

#include <benchmark/benchmark.h>

#include "scripted_session.h"

namespace {

using namespace embody;

void BM_AvatarTick(benchmark::State& state) {
  const int avatars = int(state.range(0));
  const std::vector<core::TrackingInput> session = bench::scripted_session();
  const int length = int(session.size());
  std::vector<core::BodySolver> solvers(static_cast<std::size_t>(avatars));
  std::vector<core::SolveOutput> outputs(static_cast<std::size_t>(avatars));
  std::vector<int> phase(static_cast<std::size_t>(avatars));
  const core::SolverParams params = core::SolverParams::embody();
  for (int a = 0; a < avatars; ++a) {
    phase[std::size_t(a)] = (a * 97) % length;
    if (solvers[std::size_t(a)].calibrate(core::BodyProfile{}, params,
                                          session[std::size_t(phase[std::size_t(a)])]) !=
        core::CalibrationError::ok) {
      state.SkipWithError("calibration failed");
      return;
    }
  }
  int tick = 0;
  for (auto _ : state) {
    for (int a = 0; a < avatars; ++a) {
      const auto& in = session[std::size_t((tick + phase[std::size_t(a)]) % length)];
      const core::InputError e =
          solvers[std::size_t(a)].step(bench::kDt, in, outputs[std::size_t(a)]);
      benchmark::DoNotOptimize(e);
    }
    benchmark::ClobberMemory();
    ++tick;
  }
  const double avatar_ticks = double(state.iterations()) * avatars;
  state.SetItemsProcessed(int64_t(avatar_ticks));
  // kIsRate | kInvert turns "avatar-ticks per second" into "seconds per avatar-tick"; the 1e-9
  // makes it nanoseconds.
  state.counters["ns_per_avatar_tick"] = benchmark::Counter(
      avatar_ticks * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_AvatarTick)->Arg(1)->Arg(64)->Arg(4096)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
