#include "options.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "embody/client/cli.h"

namespace embody::loadgen {

const char* const kHelp = R"(embody-loadgen: load-test one embody-server with many simulated users

usage: embody-loadgen [options]

One process, asynchronous (Asio): N users in rooms of M, each a WebSocket connection that joins
and streams 3-point poses from the bundled motion capture. Measured per user and per group:
latency from sending a pose to the first frame that carries its seq (frames carry each avatar's
last applied seq), frames per second against the server's tick, frames missed (gaps in tick
numbers), bytes up and down, connect/join errors and close codes; then the server's /metrics.

Load
  --url URL             endpoint (default ws://127.0.0.1:8080/v1/avatar)
  --allow-remote        allow a host other than 127.0.0.0/8, ::1, localhost (refused otherwise)
  --users N             simulated users (default 100)
  --room-size M         users per room; rooms are PREFIX-0, PREFIX-1, ... (default 20)
  --room-prefix PREFIX  (default load)
  --rate HZ|tick        poses per second per user, 1..120, or `tick`: the tick rate the
                        server's welcome announces (default; a pose that a later one replaces
                        before the tick takes it is wasted work on both ends). VR headsets send
                        at their display rate instead: --rate 72, 90 or 120
  --ramp S              connections start evenly over S seconds (default 2)
  --warmup S            after the ramp, S seconds before measuring (default 1)
  --duration S          measured seconds (default 10). The whole run is bounded by
                        ramp + warmup + duration + 8 s (scrape and close), whatever happens.
  --max-connections N   refuse to run more than N connections (default 5000)
  --io-threads N        network threads, 1..2 (default 1)
  --mocap DIR           BVH clips for the poses (default: the repository's data/mocap)
  --spread M            users of a room stand on a grid M metres apart (default 1.5)

Fault modes (shares of the users, disjoint; the rest are "healthy" and reported separately)
  --stalled SHARE       never read from the socket after the handshake (slow consumers)
  --churn SHARE         disconnect and rejoin every --churn-period seconds (+-50 %)
  --churn-period S      (default 2)
  --invalid SHARE       every other pose is invalid (truncated, wrong version, or a JSON pose
                        with a non-unit quaternion), the others valid

Report
  --json FILE           also write the results as JSON to FILE ('-' for stdout)
  --metrics-url URL     scrape this when the window opens and at the end (default
                        http://HOST:PORT/metrics of --url; 'none' to skip)
  --server-pid PID      sample the server's CPU (user and kernel, per message in and out
                        over the window from /metrics, per user) and RSS from /proc
  --progress S          a progress line every S seconds on stderr (default 1; 0: none)
  --seed N              fault-role and timing seed (default 1)

Verdicts (exit status 1 when one fails)
  --fail-p99-ms MS      healthy users' p99 latency above MS
  --fail-on-missed      any frame missed by a healthy user (tick gap) while measuring
  --min-joined SHARE    with a verdict: share of healthy users that must join (default 1)

  -h, --help            this text

Exit status: 0 ok, 1 a verdict failed, 2 usage error or the run could not start.
)";

namespace {

using embody::client::cli::number;

void require(bool ok, const std::string& message) {
  if (!ok)
    throw std::invalid_argument(message);
}

}  // namespace

Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() { return embody::client::cli::value_after(argc, argv, i, arg); };
    auto integer = [&]() { return static_cast<int>(number(arg, value())); };
    if (arg == "-h" || arg == "--help") {
      std::fputs(kHelp, stdout);
      std::exit(0);
    } else if (arg == "--url") {
      o.url = value();
    } else if (arg == "--allow-remote") {
      o.allow_remote = true;
    } else if (arg == "--users") {
      o.users = integer();
    } else if (arg == "--room-size") {
      o.room_size = integer();
    } else if (arg == "--room-prefix") {
      o.room_prefix = value();
    } else if (arg == "--rate") {
      const std::string v = value();
      o.rate_hz = v == "tick" ? 0.0 : number(arg, v);
    } else if (arg == "--ramp") {
      o.ramp_s = number(arg, value());
    } else if (arg == "--warmup") {
      o.warmup_s = number(arg, value());
    } else if (arg == "--duration") {
      o.duration_s = number(arg, value());
    } else if (arg == "--max-connections") {
      o.max_connections = integer();
    } else if (arg == "--io-threads") {
      o.io_threads = integer();
    } else if (arg == "--mocap") {
      o.mocap_dir = value();
    } else if (arg == "--spread") {
      o.spread_m = number(arg, value());
    } else if (arg == "--stalled") {
      o.stalled_share = number(arg, value());
    } else if (arg == "--churn") {
      o.churn_share = number(arg, value());
    } else if (arg == "--churn-period") {
      o.churn_period_s = number(arg, value());
    } else if (arg == "--invalid") {
      o.invalid_share = number(arg, value());
    } else if (arg == "--json") {
      o.json_path = value();
    } else if (arg == "--metrics-url") {
      o.metrics_url = value();
    } else if (arg == "--server-pid") {
      o.server_pid = integer();
    } else if (arg == "--progress") {
      o.progress_s = number(arg, value());
    } else if (arg == "--seed") {
      o.seed = static_cast<std::uint64_t>(number(arg, value()));
    } else if (arg == "--fail-p99-ms") {
      o.fail_p99_ms = number(arg, value());
    } else if (arg == "--fail-on-missed") {
      o.fail_on_missed = true;
    } else if (arg == "--min-joined") {
      o.min_joined_share = number(arg, value());
    } else {
      throw std::invalid_argument("unknown argument '" + arg + "' (see --help)");
    }
  }
  require(o.users >= 1, "--users must be >= 1");
  require(o.max_connections >= 1, "--max-connections must be >= 1");
  require(o.users <= o.max_connections, "--users " + std::to_string(o.users) +
                                            " exceeds --max-connections " +
                                            std::to_string(o.max_connections));
  require(o.room_size >= 1 && o.room_size <= 64, "--room-size must be 1..64");
  require(o.rate_hz == 0.0 || (o.rate_hz >= 1.0 && o.rate_hz <= 120.0),
          "--rate must be 1..120 or tick");
  require(o.ramp_s >= 0.0 && o.ramp_s <= 600.0, "--ramp must be 0..600");
  require(o.warmup_s >= 0.0 && o.warmup_s <= 600.0, "--warmup must be 0..600");
  require(o.duration_s > 0.0 && o.duration_s <= 3600.0, "--duration must be > 0 and <= 3600");
  require(o.io_threads >= 1 && o.io_threads <= 2, "--io-threads must be 1 or 2");
  for (double share : {o.stalled_share, o.churn_share, o.invalid_share}) {
    require(share >= 0.0 && share <= 1.0, "fault shares must be within 0..1");
  }
  require(o.stalled_share + o.churn_share + o.invalid_share <= 1.0,
          "--stalled + --churn + --invalid must not exceed 1");
  require(o.churn_period_s >= 0.2, "--churn-period must be >= 0.2");
  require(o.min_joined_share >= 0.0 && o.min_joined_share <= 1.0, "--min-joined must be 0..1");
  return o;
}

}  // namespace embody::loadgen
