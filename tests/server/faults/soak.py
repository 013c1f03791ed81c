#!/usr/bin/env python3
"""Soak: embody-loadgen's N users streaming at R Hz against one embody-server (meant for the
ASan/UBSan build: embody-server-asan, which scripts/asan-soak builds and runs this against) for D
seconds. Prints the server's RSS slope (a least-squares line through one sample every 5 s
after --warmup, in MB per minute), its tick overruns and skipped ticks (/metrics), the load generator's verdict, and every
sanitizer report in the server's log. Exit status 0 when the log has no sanitizer report, the
load generator ran (every user joined, none disconnected) and the RSS slope is under
--max-slope; frames missed and overruns are reported, not judged (an ASan build on a shared
machine runs slower than the tick). The slope is judged only with at least two minutes of samples
after the warm-up: under ASan the server's RSS grows by about 100 MB over its first minute while
the allocator's quarantine of freed memory fills (319 -> 421 MB here, then flat), which a shorter
run cannot tell from a leak; a shorter run prints it as not judged.

  tests/server/faults/soak.py --server build/fuzz/server/fuzz/embody-server-asan \\
      --loadgen build/ci/clients/loadgen/embody-loadgen --users 100 --rate 90 --seconds 600"""
import argparse
import json
import subprocess
import sys
import tempfile
import threading
import time

import probe

SANITIZER_MARKERS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:",
                     "SUMMARY: UndefinedBehaviorSanitizer")


def slope_mb_per_min(samples):
    """Least-squares slope of (seconds, bytes) samples, in MB per minute."""
    n = len(samples)
    if n < 2:
        return 0.0
    mt = sum(t for t, _ in samples) / n
    mr = sum(r for _, r in samples) / n
    var = sum((t - mt) ** 2 for t, _ in samples)
    cov = sum((t - mt) * (r - mr) for t, r in samples)
    return (cov / var) * 60 / 2**20 if var else 0.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--server", required=True)
    ap.add_argument("--loadgen", required=True)
    ap.add_argument("--users", type=int, default=100)
    ap.add_argument("--rate", type=int, default=90)
    ap.add_argument("--seconds", type=int, default=600)
    ap.add_argument("--max-slope", type=float, default=1.0, help="MB per minute (default 1)")
    ap.add_argument("--warmup", type=float, default=60.0,
                    help="seconds before RSS samples count (default 60: ASan's quarantine fills)")
    args = ap.parse_args(argv)
    server = probe.Server(args.server, ["--log-level", "warn"],
                          env={"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0",
                               "UBSAN_OPTIONS": "print_stacktrace=1"})
    samples = []
    done = threading.Event()
    healthy = {}

    def sample():
        start = time.monotonic()
        while not done.wait(5.0):
            t = time.monotonic() - start
            samples.append((t, probe.rss_bytes(server.proc.pid)))

    sampler = threading.Thread(target=sample, daemon=True)
    with tempfile.NamedTemporaryFile(suffix=".json") as report:
        try:
            sampler.start()
            lg = subprocess.run(
                [args.loadgen, "--url", server.ws_url, "--users", str(args.users),
                 "--room-size", "20", "--rate", str(args.rate), "--ramp", "2", "--warmup", "1",
                 "--duration", str(args.seconds), "--server-pid", str(server.proc.pid),
                 "--progress", "60", "--json", report.name],
                timeout=args.seconds + 120)
            done.set()
            m = probe.metrics(server.port)
        finally:
            done.set()
            server.stop()
        result = json.loads(open(report.name).read() or "{}")
    log = server.log_path.read_text(errors="replace")
    reports = [line for line in log.splitlines() if any(k in line for k in SANITIZER_MARKERS)]
    settled = [(t, r) for t, r in samples if t >= args.warmup]  # past the allocator's growth
    slope = slope_mb_per_min(settled)
    slope_judged = len(settled) >= 2 and settled[-1][0] - settled[0][0] >= 120.0
    ticks = m.get("embody_ticks_total", 0)
    print(f"soak: {args.users} users x {args.rate} Hz for {args.seconds} s: loadgen exit "
          f"{lg.returncode}; server RSS {samples[0][1] / 2**20 if samples else 0:.1f} -> "
          f"{samples[-1][1] / 2**20 if samples else 0:.1f} MB, slope {slope:+.3f} MB/min "
          f"({len(settled)} samples after {args.warmup:.0f} s"
          f"{'' if slope_judged else '; not judged: under two minutes of them'}); "
          f"ticks {ticks:.0f}, overruns "
          f"{m.get('embody_tick_overruns_total', 0):.0f}, skipped "
          f"{m.get('embody_ticks_skipped_total', 0):.0f}; sanitizer reports: {len(reports)}")
    for line in reports[:20]:
        print("soak:   " + line)
    healthy = result.get("groups", {}).get("healthy", {})
    if healthy:
        print(f"soak: loadgen: {healthy.get('joined')} joined, {healthy.get('frames_per_s_mean', 0):.1f}"
              f" frames/s mean, {healthy.get('frames_missed')} frames missed, latency p99 "
              f"{healthy.get('latency_ms', {}).get('p99')} ms, {healthy.get('disconnects')} "
              f"disconnects; load generator behind: {result.get('loadgen_behind')}")
    ran = (healthy.get("joined") == args.users and healthy.get("joined_whole_window") == args.users
           and healthy.get("disconnects") == 0)
    ok = not reports and ran and (not slope_judged or slope < args.max_slope)
    print(f"soak: {'ok' if ok else 'FAILED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
