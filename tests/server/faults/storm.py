#!/usr/bin/env python3
"""Reconnect storm: N clients in rooms of M drop their connections at the same instant and
reconnect at once, for R rounds. Each round passes when every client is back (upgraded, joined,
welcomed) within --back-within seconds and the server shows exactly N connections and N avatars
(no ghost left from the dropped connections). After the last round every client leaves, and the
server's open file descriptors must equal the baseline and its RSS must be within
--rss-tolerance of it. The baseline is taken after one warm-up connect-and-drop of all N (the
allocator keeps what a first round grows; a leak grows on every round).

Clients use source addresses 127.0.0.2 .. so that no address has more than --per-address of
them (the server caps pending connections per address: --max-pending-per-address); a refused
connection is retried after a short random pause, as a real client's backoff would.

  tests/server/faults/storm.py --server build/ci/server/embody-server            # 500 x 10
  tests/server/faults/storm.py --server ... --clients 100 --rounds 10             # make test's
Exit status 0 when every round and the final check pass; the figures are printed either way."""
import argparse
import asyncio
import random
import sys
import time

import probe
import rawws


async def connect_and_join(port, index, room_size, per_address, deadline):
    """One client back: upgrade (retried until `deadline`), join, welcome, one pose. Returns
    (connection, drain task, refusals)."""
    source = f"127.0.0.{2 + index // per_address}"
    refusals = 0
    while True:
        try:
            conn = await rawws.Connection.open(port, source=source, timeout=5.0)
            break
        except (rawws.Refused, ConnectionError, OSError, asyncio.IncompleteReadError,
                asyncio.TimeoutError):
            refusals += 1
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(random.uniform(0.05, 0.25))
    conn.send_text(rawws.join_text(f"storm-{index // room_size}", f"c{index}"))
    await conn.recv_type("welcome", timeout=max(1.0, deadline - time.monotonic()))
    conn.send_binary(rawws.standing_pose(1, 0.0, x=(index % room_size) * 1.5))
    return conn, asyncio.create_task(conn.drain()), refusals


async def bring_back(port, n, room_size, per_address, within):
    start = time.monotonic()
    deadline = start + within
    backs = [None] * n

    async def one(i):
        result = await connect_and_join(port, i, room_size, per_address, deadline)
        backs[i] = time.monotonic() - start
        return result

    results = await asyncio.gather(*(one(i) for i in range(n)), return_exceptions=True)
    failed = [r for r in results if isinstance(r, BaseException)]
    clients = [r for r in results if not isinstance(r, BaseException)]
    return clients, failed, [b for b in backs if b is not None]


def drop_all(clients):
    for conn, task, _ in clients:
        conn.abort()
        task.cancel()


async def server_state(port, pid):
    rooms = await asyncio.to_thread(probe.rooms, port)
    m = await asyncio.to_thread(probe.metrics, port)
    return {"avatars": rooms["avatar_count"], "rooms": rooms["room_count"],
            "connections": int(m["embody_connections"]),
            "pending": int(m["embody_pending_connections"]), "fds": probe.fd_count(pid),
            "rss_mb": probe.rss_bytes(pid) / 2**20}


async def settle(port, pid, want, timeout=3.0):
    """Polls the server until `want(state)` holds or `timeout`; returns the last state."""
    deadline = time.monotonic() + timeout
    while True:
        s = await server_state(port, pid)
        if want(s) or time.monotonic() > deadline:
            return s
        await asyncio.sleep(0.1)


async def storm(port, pid, n, rounds, room_size, per_address, within, rss_tolerance, log):
    ok = True
    # Warm-up: all N once, then all gone; the baseline follows.
    clients, failed, _ = await bring_back(port, n, room_size, per_address, within)
    if failed:
        log(f"storm: warm-up: {len(failed)} of {n} clients did not join: {failed[0]!r}")
        return False
    drop_all(clients)
    base = await settle(port, pid, lambda s: s["connections"] == 0 and s["avatars"] == 0, 5.0)
    base_fds = base["fds"]
    log(f"storm: baseline after warm-up: {base_fds} fds, RSS {base['rss_mb']:.1f} MB")

    clients, failed, _ = await bring_back(port, n, room_size, per_address, within)
    if failed:
        log(f"storm: {len(failed)} of {n} clients did not join: {failed[0]!r}")
        return False
    for r in range(1, rounds + 1):
        drop_all(clients)  # every client vanishes at the same instant (no closing handshake)
        clients, failed, backs = await bring_back(port, n, room_size, per_address, within)
        refusals = sum(c[2] for c in clients)
        s = await settle(port, pid, lambda s: s["connections"] == n and s["avatars"] == n and
                         s["fds"] == base_fds + n)
        backs.sort()
        slowest = backs[-1] if backs else float("nan")
        p50 = backs[len(backs) // 2] if backs else float("nan")
        round_ok = (not failed and slowest <= within and s["connections"] == n and
                    s["avatars"] == n and s["fds"] == base_fds + n)
        ok &= round_ok
        log(f"storm: round {r}/{rounds}: {len(clients)}/{n} back, p50 {p50:.2f} s, slowest "
            f"{slowest:.2f} s (bound {within:.0f} s), {refusals} refused attempts retried; "
            f"server: {s['connections']} connections, {s['avatars']} avatars in {s['rooms']} "
            f"rooms, {s['fds']} fds (baseline + {s['fds'] - base_fds}), RSS {s['rss_mb']:.1f} MB"
            f"{'' if round_ok else '  FAILED'}")
        if failed:
            log(f"storm:   first failure: {failed[0]!r}")
    for conn, task, _ in clients:
        await conn.close()
        task.cancel()
    end = await settle(port, pid, lambda s: s["connections"] == 0 and s["avatars"] == 0 and
                       s["fds"] == base_fds, 5.0)
    rss_ok = end["rss_mb"] <= base["rss_mb"] * (1 + rss_tolerance)
    end_ok = (end["connections"] == 0 and end["avatars"] == 0 and end["rooms"] == 0 and
              end["fds"] == base_fds and rss_ok)
    log(f"storm: after the last round, all gone: {end['connections']} connections, "
        f"{end['avatars']} avatars, {end['rooms']} rooms, {end['fds']} fds (baseline {base_fds}), "
        f"RSS {end['rss_mb']:.1f} MB (baseline {base['rss_mb']:.1f} MB, "
        f"{100 * (end['rss_mb'] / base['rss_mb'] - 1):+.1f} %, bound +{100 * rss_tolerance:.0f} %)"
        f"{'' if end_ok else '  FAILED'}")
    if end["fds"] != base_fds:
        log(f"storm: the server's descriptors now: {probe.fd_kinds(pid)}; "
            f"{end['pending']} pending connections")
        text = await asyncio.to_thread(probe.http_get, port, "/metrics")
        log("storm: " + "; ".join(line for line in text.splitlines()
                                   if line.startswith(("embody_closes_total", "embody_handshakes_refused"))))
        start = time.monotonic()
        late = await settle(port, pid, lambda s: s["fds"] == base_fds, 60.0)
        log(f"storm: {late['fds'] - base_fds} descriptors above the baseline "
            f"{time.monotonic() - start + 5:.1f} s after the clients left")
    return ok and end_ok


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--server", required=True, help="embody-server binary")
    ap.add_argument("--clients", type=int, default=500)
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--room-size", type=int, default=20)
    ap.add_argument("--per-address", type=int, default=16,
                    help="clients per source address (the server's default cap is 32)")
    ap.add_argument("--back-within", type=float, default=10.0, help="seconds (default 10)")
    ap.add_argument("--rss-tolerance", type=float, default=0.10,
                    help="RSS growth allowed over the baseline, as a share (default 0.10)")
    ap.add_argument("--server-arg", action="append", default=[],
                    help="an extra server flag (repeatable)")
    args = ap.parse_args(argv)
    server = probe.Server(args.server, ["--log-level", "warn", "--max-connections",
                                        str(max(4096, 2 * args.clients))] + args.server_arg)
    try:
        ok = asyncio.run(storm(server.port, server.proc.pid, args.clients, args.rounds,
                               args.room_size, args.per_address, args.back_within,
                               args.rss_tolerance, lambda line: print(line, flush=True)))
    finally:
        server.stop()
    print(f"storm: {'ok' if ok else 'FAILED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
