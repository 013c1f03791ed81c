"""Fault tests of embody-server on 127.0.0.1 (issue: what a production WebSocket service runs):
the short versions of the reconnect storm and the slowloris accept-pressure run. The long
versions are the command-line tools beside this file (docs/operations.md, "Fault tests")."""
import asyncio

import probe
import slowloris
import storm


def test_reconnect_storm_of_100_clients_all_back_each_round_without_ghosts_or_leaks(start_server):
    server = start_server("--log-level", "warn")
    lines = []
    ok = asyncio.run(storm.storm(server.port, server.proc.pid, n=100, rounds=10, room_size=20,
                                 per_address=16, within=10.0, rss_tolerance=0.10,
                                 log=lines.append))
    print("\n".join(lines))
    assert ok, "\n".join(lines)


def test_healthz_is_never_reset_during_a_slowloris_from_other_addresses(start_server):
    server = start_server("--log-level", "warn")
    counts, _ = asyncio.run(slowloris.pressure(server.port, sockets=200, per_address=16,
                                               same_address=False, requests=500, workers=8))
    assert counts == {"ok": 500}
    refused = probe.metrics(server.port)
    assert not any(k.startswith("embody_handshakes_refused") for k in refused), refused


def test_a_slowloris_from_the_healthcheckers_address_fills_its_pending_cap_but_not_the_metrics_port(
        start_server):
    # The cap on pending connections per address (--max-pending-per-address, 32) refuses the
    # address's next connections with a reset: a health check sharing the slow address is reset,
    # which is what a single reset /healthz right after a slowloris was. The --metrics-listen port
    # has no pending caps, so a health check there is always answered.
    metrics_port = probe.e2e_fixtures.free_port()
    server = start_server("--log-level", "warn", "--metrics-listen", f"127.0.0.1:{metrics_port}")
    counts, _ = asyncio.run(slowloris.pressure(server.port, sockets=40, per_address=16,
                                               same_address=True, requests=50, workers=4))
    assert counts == {"reset": 50}
    refused = probe.metrics(metrics_port)
    assert refused['embody_handshakes_refused_total{reason="pending_per_address"}'] >= 50
    counts, _ = asyncio.run(slowloris.pressure(server.port, sockets=40, per_address=16,
                                               same_address=True, requests=200, workers=4,
                                               health_port=metrics_port))
    assert counts == {"ok": 200}


async def _network_faults(server):
    import time
    import faultproxy
    import rawws

    proxy = await faultproxy.FaultProxy(server.port).start()
    direct = []
    for i in range(4):
        conn = await rawws.Connection.open(server.port)
        conn.send_text(rawws.join_text("net", f"direct-{i}"))
        await conn.recv_type("welcome")
        conn.send_binary(rawws.standing_pose(1, 0.0, x=1.5 * i))
        direct.append(conn)

    async def faulty_client(name):
        conn = await rawws.Connection.open(proxy.port)
        conn.send_text(rawws.join_text("net", name))
        await conn.recv_type("welcome")
        conn.send_binary(rawws.standing_pose(1, 0.0, x=-1.5))
        return conn, asyncio.create_task(conn.drain())

    clocks = [faultproxy.FrameClock(c) for c in direct]

    async def others(seconds):
        """The direct clients' lowest frame rate and highest p99 frame gap over `seconds`."""
        start = time.monotonic()
        await asyncio.sleep(seconds)
        results = [c.window(start, start + seconds) for c in clocks]
        return min(r[0] for r in results), max(r[1] for r in results)

    def names():
        return {a["name"] for r in probe.rooms(server.port)["rooms"] for a in r["avatars"]}

    report = {}
    faulty, drain = await faulty_client("faulty")
    report["baseline"] = await others(3.0)
    proxy.latency_s, proxy.bytes_per_s = 0.2, 20_000
    report["latency 200 ms + 20 kB/s"] = await others(3.0)
    proxy.latency_s, proxy.bytes_per_s = 0.0, None

    proxy.stalled = True
    stall_start = time.monotonic()
    stats = asyncio.create_task(others(4.0))
    cut_after = None
    while time.monotonic() - stall_start < 4.0:
        if "faulty" not in await asyncio.to_thread(names):
            cut_after = time.monotonic() - stall_start
            break
        await asyncio.sleep(0.02)
    report["stalled one"] = await stats
    report["stall cut after s"] = cut_after
    proxy.stalled = False
    drain.cancel()
    proxy.reset()

    faulty, drain = await faulty_client("reset-me")
    await asyncio.sleep(0.5)
    proxy.reset()
    reset_start = time.monotonic()
    gone_after = None
    while time.monotonic() - reset_start < 3.0:
        if "reset-me" not in await asyncio.to_thread(names):
            gone_after = time.monotonic() - reset_start
            break
        await asyncio.sleep(0.01)
    report["reset gone after s"] = gone_after
    report["after reset"] = await others(2.0)
    drain.cancel()
    for clock in clocks:
        clock.stop()
    for conn in direct:
        await conn.close()
    await proxy.stop()
    return report


def test_network_faults_on_one_client_leave_the_others_frames_alone(start_server):
    # One client through the fault proxy, four direct, all in one room (the same frame goes to
    # all five). Stall timeout 1 s and the smallest send buffer, so a stall is noticed at once.
    server = start_server("--log-level", "warn", "--stall-timeout-ms", "1000",
                          "--send-buffer-bytes", "4096")
    report = asyncio.run(_network_faults(server))
    print(report)
    base_fps, base_p99 = report["baseline"]
    assert base_fps > 40, report  # a sanity bound: the machine may be shared
    for phase in ("latency 200 ms + 20 kB/s", "stalled one", "after reset"):
        fps, p99 = report[phase]
        assert fps >= 0.9 * base_fps, (phase, report)
        assert p99 <= max(2 * base_p99, base_p99 + 15), (phase, report)
    # Cut: the stall timeout (1 s) after the write stopped, plus up to 1 s for the watch.
    assert report["stall cut after s"] is not None and report["stall cut after s"] <= 2.5, report
    assert report["reset gone after s"] is not None and report["reset gone after s"] <= 1.0, report
