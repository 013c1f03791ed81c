// Runs `avatars` x `ticks` avatar-ticks of the scripted session, for instruction counting:
//
//   valgrind --tool=callgrind --toggle-collect='embody::core::BodySolver::step*'
//            ./embody_core_tick_count 64 600      (one command line)
//
// Ir of the collected region / (avatars * ticks) = instructions per avatar-tick (bench/README.md).
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "scripted_session.h"

int main(int argc, char** argv) {
  using namespace embody;
  const int avatars = argc > 1 ? std::atoi(argv[1]) : 64;
  const int ticks = argc > 2 ? std::atoi(argv[2]) : 600;
  const std::vector<core::TrackingInput> session = bench::scripted_session();
  const int length = int(session.size());
  std::vector<core::BodySolver> solvers(static_cast<std::size_t>(avatars));
  core::SolveOutput out;
  for (int a = 0; a < avatars; ++a) {
    if (solvers[std::size_t(a)].calibrate(core::BodyProfile{}, core::SolverParams::embody(),
                                          session[std::size_t((a * 97) % length)]) !=
        core::CalibrationError::ok) {
      return 1;
    }
  }
  unsigned events = 0;
  for (int t = 0; t < ticks; ++t) {
    for (int a = 0; a < avatars; ++a) {
      const auto& in = session[std::size_t((t + a * 97) % length)];
      if (solvers[std::size_t(a)].step(bench::kDt, in, out) != core::InputError::ok) {
        return 1;
      }
      events += out.event_count;
    }
  }
  std::printf("%d avatar-ticks, %u foot events\n", avatars * ticks, events);
  return 0;
}
