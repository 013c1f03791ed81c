// Google Benchmark of the whole per-avatar tick (BodySolver::step) over a scripted session, for 1,
// 64 and 4,096 avatars. Reports ns_per_avatar_tick. bench/README.md has the figures.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#ifdef EMBODY_BENCH_MATCH
#include "embody/motion_db/capture_database.h"
#endif

#include "scripted_session.h"

namespace {

using namespace embody;

#ifdef EMBODY_BENCH_MATCH
// The match gait's database, built once: data/mocap (and data/mocap/corpus when present) plus any
// folders in EMBODY_MATCH_DB (colon-separated).
const core::MotionDatabase& match_database() {
  static const core::MotionDatabaseStorage storage = [] {
    std::vector<std::string> dirs = {EMBODY_MOCAP_DIR};
    if (std::filesystem::is_directory(EMBODY_MOCAP_DIR "/corpus")) {
      dirs.emplace_back(EMBODY_MOCAP_DIR "/corpus");
    }
    if (const char* extra = std::getenv("EMBODY_MATCH_DB")) {
      std::string list = extra;
      for (std::size_t at = 0; at <= list.size();) {
        const std::size_t end = std::min(list.find(':', at), list.size());
        if (end > at) {
          dirs.push_back(list.substr(at, end - at));
        }
        at = end + 1;
      }
    }
    return motion_db::build_motion_database(dirs, {}, 60.0);
  }();
  static const core::MotionDatabase view = storage.view();
  return view;
}
#endif

void run_avatar_ticks(benchmark::State& state, const core::SolverParams& params,
                      const core::MotionDatabase* database) {
  const int avatars = int(state.range(0));
  const std::vector<core::TrackingInput> session = bench::scripted_session();
  const int length = int(session.size());
  std::vector<core::BodySolver> solvers(static_cast<std::size_t>(avatars));
  std::vector<core::SolveOutput> outputs(static_cast<std::size_t>(avatars));
  std::vector<int> phase(static_cast<std::size_t>(avatars));
  for (int a = 0; a < avatars; ++a) {
    phase[std::size_t(a)] = (a * 97) % length;
    solvers[std::size_t(a)].set_motion_database(database);
    // As the server does (server/sim/hub_tick.cpp): the avatars' searches spread over the ticks of
    // the search interval by id, not all on one tick.
    solvers[std::size_t(a)].set_match_search_phase(
        core::match_search_phase(a, params.match_search_interval_s, bench::kDt));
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
void BM_AvatarTick(benchmark::State& state) {
  run_avatar_ticks(state, core::SolverParams::embody(), nullptr);
}
BENCHMARK(BM_AvatarTick)->Arg(1)->Arg(64)->Arg(4096)->Unit(benchmark::kMicrosecond);

#ifdef EMBODY_BENCH_MATCH
// The match preset (docs/motion-matching.md): the same session, the lower body matched.
void BM_AvatarTickMatch(benchmark::State& state) {
  const core::MotionDatabase& db = match_database();
  state.counters["database_frames"] = db.frame_count;
  run_avatar_ticks(state, core::SolverParams::match(), &db);
}
BENCHMARK(BM_AvatarTickMatch)->Arg(1)->Arg(64)->Arg(4096)->Unit(benchmark::kMicrosecond);
#endif

}  // namespace

BENCHMARK_MAIN();
