"""The room-affine gateway end to end (docs/operations.md, "Many servers"): nginx with
docker/nginx/embody-gateway.conf.in in front of three embody-servers on 127.0.0.1, 30 clients in
10 rooms connecting through it with `?room=` in the URL.

It checks that every room's members are on one server (each server's /v1/rooms) and that rooms
spread over at least two servers; that no frame crosses rooms (every body in a frame stands where
its room's members stand, and has a member's avatar id); then sends SIGTERM to the server with the
most rooms and checks that its members, closed with 1001, reconnect with backoff through the
gateway, land together on one surviving server and get frames with their own bodies again within
RETURN_BOUND_S, while the members on the other servers miss no frame. It prints rooms per server,
the return times (p50, max) and the frames missed.
"""

import asyncio
import json
import signal
import statistics
import time
import urllib.request

from embody_client import Backoff, EmbodyClient, peek_frame_bodies, should_reconnect

ROOMS = 10
MEMBERS_PER_ROOM = 3
POSE_HZ = 30
# A drained room's member is back (frames with its own body flowing) within this many seconds of
# the SIGTERM: the 1001 comes at once, the first retry 0.2-0.25 s later (Backoff below), nginx
# moves past the closed listener on the first refused connect, and the new server calibrates from
# the first pose. Measured on a shared 2-core machine: about 0.3-0.5 s; the bound leaves room for
# a loaded one.
RETURN_BOUND_S = 5.0
# The drained server's process is gone within this long of the SIGTERM (2 s for the closing
# handshakes, the tick's stop, and main.cpp's 2.5 s watchdog behind them).
EXIT_BOUND_S = 5.0
STEADY_S = 1.5  # frames watched before the drain and after the return


def room_name(i):
    return f"room-{i}"


def room_x(i):
    """Where room i's members stand: 2 m apart along x, so a body in a frame names its room."""
    return -9.0 + 2.0 * i


class Member:
    """One client through the gateway: streams a standing pose, records every frame, and after a
    retryable close reconnects (Backoff) to the same room."""

    def __init__(self, base_url, room_index, index):
        self.room_index = room_index
        self.room = room_name(room_index)
        self.x = room_x(room_index) + 0.3 * (index - 1)
        self.client = EmbodyClient(base_url, room=self.room, name=f"m{room_index}-{index}",
                                   height_m=1.7, open_timeout=5.0, decode_frames=False)
        self.avatar_ids = set()  # every avatar id this member had (one per connection)
        self.frames = []  # (arrival, connection, tick, [(avatar id, root x)])
        self.connection = 0
        self.closed_at = None
        self.close_code = None
        self.close_reason = ""
        self.back_at = None  # first frame with its own body on the new connection
        self.seq = 0

    async def _send_poses(self):
        while True:
            self.seq += 1
            hmd = ((self.x, 1.6, 0.0), (0.0, 0.0, 0.0, 1.0))
            left = ((self.x - 0.25, 1.0, -0.15), (0.0, 0.0, 0.0, 1.0))
            right = ((self.x + 0.25, 1.0, -0.15), (0.0, 0.0, 0.0, 1.0))
            try:
                await self.client.send_pose(self.seq, self.seq / POSE_HZ, hmd, left, right)
            except Exception:  # the connection ended: run() notices through wait_closed()
                return
            await asyncio.sleep(1.0 / POSE_HZ)

    async def _record_frames(self, connection, own_id):
        while True:
            # 30 sockets of 60 frames a second in one Python process: read ids and roots only.
            tick, roots = peek_frame_bodies(await self.client.next_frame(timeout=3600))
            now = time.monotonic()
            bodies = [(avatar_id, root[0]) for avatar_id, root in roots]
            self.frames.append((now, connection, tick, bodies))
            if connection > 0 and self.back_at is None and any(i == own_id for i, _ in bodies):
                self.back_at = now

    async def run(self, stop):
        await self.client.connect()
        stopping = asyncio.ensure_future(stop.wait())
        while True:
            own_id = self.client.avatar_id
            self.avatar_ids.add(own_id)
            tasks = [asyncio.ensure_future(self._send_poses()),
                     asyncio.ensure_future(self._record_frames(self.connection, own_id))]
            closed = asyncio.ensure_future(self.client.wait_closed())
            await asyncio.wait({closed, stopping}, return_when=asyncio.FIRST_COMPLETED)
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            if stopping.done():
                closed.cancel()
                try:
                    await asyncio.wait_for(self.client.close(), 3)
                except (asyncio.TimeoutError, OSError):
                    pass  # the test is over; the fixtures stop the servers
                return
            self.closed_at = time.monotonic()
            self.close_code = self.client.close_code
            self.close_reason = self.client.ws.close_reason or ""
            assert should_reconnect(self.close_code), (self.room, self.close_code)
            await self.client.reconnect(Backoff(initial_s=0.25, max_s=2.0), give_up_after_s=15)
            self.connection += 1


def rooms_on(server):
    """room -> avatar count, from the server's /v1/rooms."""
    with urllib.request.urlopen(f"http://127.0.0.1:{server.port}/v1/rooms", timeout=5) as r:
        doc = json.loads(r.read())
    return {room["room"]: room["avatar_count"] for room in doc["rooms"]}


def placement(servers):
    """room -> [index of each server that has it]."""
    where = {}
    for index, server in enumerate(servers):
        for room in rooms_on(server):
            where.setdefault(room, []).append(index)
    return where


def missed_frames(frames, since, until):
    """Frames a member did not get between two arrivals: gaps in the tick numbers, one
    connection."""
    ticks = [tick for at, _, tick, _ in frames if since <= at <= until]
    return sum(b - a - 1 for a, b in zip(ticks, ticks[1:]) if b > a + 1)


def crossings(members):
    """Bodies that appear in a frame of a room they are not in: an avatar id that no member of the
    room ever had, or a root more than 0.8 m (along x) from where the room's members stand."""
    ids_of_room = {}
    for m in members:
        ids_of_room.setdefault(m.room_index, set()).update(m.avatar_ids)
    bad = []
    for m in members:
        for _, _, tick, bodies in m.frames:
            for avatar_id, x in bodies:
                if avatar_id not in ids_of_room[m.room_index] or abs(x - room_x(m.room_index)) > 0.8:
                    bad.append((m.room, tick, avatar_id, round(x, 3)))
    return bad


def metric(server, name):
    return server.metrics().get(name, 0.0)


def test_rooms_stay_on_one_server_and_come_back_after_a_drain(start_server, start_gateway):
    began = time.monotonic()
    # The rule gait: no motion database to build at start (the routing does not depend on it).
    # As deployed behind a gateway (docker/k8s, compose): every client shares nginx's address, so
    # the per-address pending cap is the total one.
    servers = [start_server("--log-level", "warn", "--gait", "rules",
                            "--max-pending-per-address", "512") for _ in range(3)]
    gateway = start_gateway([f"127.0.0.1:{s.port}" for s in servers])

    async def scenario():
        stop = asyncio.Event()
        members = [Member(gateway.base_url, r, i)
                   for r in range(ROOMS) for i in range(MEMBERS_PER_ROOM)]
        runs = [asyncio.ensure_future(m.run(stop)) for m in members]
        try:
            return await drive(members, stop, runs)
        finally:
            stop.set()
            _, pending = await asyncio.wait(runs, timeout=5)
            for run in pending:
                run.cancel()
            if pending:
                await asyncio.wait(pending, timeout=2)

    def say(what):
        print(f"gateway: [{time.monotonic() - began:5.1f} s] {what}", flush=True)

    async def drive(members, stop, runs):
        say(f"3 servers and nginx up; {len(members)} clients connecting")
        # Everyone joined and calibrated: each member sees its whole room in frames.
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:
            if all(m.frames and len(m.frames[-1][3]) == MEMBERS_PER_ROOM for m in members):
                break
            await asyncio.sleep(0.1)
        else:
            failed = [repr(r.exception()) for r in runs if r.done() and r.exception()]
            sizes = [len(m.frames[-1][3]) if m.frames else None for m in members]
            raise AssertionError("not every room's frames carried its 3 members within 15 s: "
                                 f"bodies in each member's last frame {sizes}; failed {failed[:3]}")

        say("every room's frames carry its 3 members")
        where = placement(servers)
        assert sorted(where) == [room_name(r) for r in range(ROOMS)], where
        for room, on in where.items():
            assert len(on) == 1, f"{room} is split over servers {on}"
        counts = [rooms_on(s) for s in servers]
        for c in counts:
            assert all(n == MEMBERS_PER_ROOM for n in c.values()), counts
        per_server = [len(c) for c in counts]
        assert sum(1 for n in per_server if n > 0) >= 2, f"rooms on one server only: {per_server}"
        assert sum(metric(s, "embody_avatars") for s in servers) == ROOMS * MEMBERS_PER_ROOM

        await asyncio.sleep(STEADY_S)
        victim = max(range(3), key=lambda i: per_server[i])
        drained_rooms = {room for room, on in where.items() if on == [victim]}
        drained = [m for m in members if m.room in drained_rooms]
        others = [m for m in members if m.room not in drained_rooms]
        survivor_indexes = [i for i in range(3) if i != victim]
        survivors = [servers[i] for i in survivor_indexes]
        skipped_before = [metric(s, "embody_ticks_skipped_total") for s in survivors]

        say(f"SIGTERM to server {victim} ({per_server[victim]} rooms)")
        sigterm_at = time.monotonic()
        servers[victim].proc.send_signal(signal.SIGTERM)
        exit_s = None
        while time.monotonic() - sigterm_at < RETURN_BOUND_S + 1:
            if exit_s is None and servers[victim].proc.poll() is not None:
                exit_s = time.monotonic() - sigterm_at
            if exit_s is not None and all(m.back_at for m in drained):
                break
            await asyncio.sleep(0.05)
        while exit_s is None and time.monotonic() - sigterm_at < EXIT_BOUND_S:
            if servers[victim].proc.poll() is not None:
                exit_s = time.monotonic() - sigterm_at
            await asyncio.sleep(0.05)
        say(f"{sum(1 for m in drained if m.back_at)} of {len(drained)} drained members back")
        await asyncio.sleep(STEADY_S)
        window_end = time.monotonic()

        assert exit_s is not None and exit_s <= EXIT_BOUND_S, f"drained server exit: {exit_s}"
        for m in drained:
            assert m.close_code == 1001, (m.room, m.close_code)
            assert "reconnect" in m.close_reason, m.close_reason
        missing = [m.room for m in drained if m.back_at is None]
        assert not missing, f"members not back within {RETURN_BOUND_S} s: {missing}"
        returns = sorted(m.back_at - sigterm_at for m in drained)

        where_after = placement(survivors)
        for room in drained_rooms:
            assert len(where_after.get(room, [])) == 1, f"{room} after the drain: {where_after}"
        for c in (rooms_on(s) for s in survivors):
            assert all(n == MEMBERS_PER_ROOM for n in c.values()), c
        moved_to = {room: survivor_indexes[where_after[room][0]] for room in drained_rooms}

        # The other servers' rooms: no close, and every tick from SIGTERM to the end arrived,
        # except slots a loaded server skipped on its own tick grid (counted by the server).
        skipped = {i: metric(servers[i], "embody_ticks_skipped_total") - b
                   for i, b in zip(survivor_indexes, skipped_before)}
        for m in others:
            assert m.closed_at is None, (m.room, m.close_code)
        gaps = {m: missed_frames(m.frames, sigterm_at - 0.5, window_end) for m in others}
        missed = sum(max(0, gap - skipped[where[m.room][0]]) for m, gap in gaps.items())
        crossed = crossings(members)
        return {
            "per_server": per_server, "victim": victim, "drained_rooms": sorted(drained_rooms),
            "moved_to": moved_to, "returns": returns, "exit_s": exit_s, "missed": missed,
            "skipped": skipped, "gaps": sum(gaps.values()), "crossed": crossed,
            "frames": sum(len(m.frames) for m in members),
            "room_back": max(max(x.back_at for x in drained if x.room == room) - sigterm_at
                             for room in drained_rooms),
        }

    r = asyncio.run(asyncio.wait_for(scenario(), 50))
    survivor_names = [i for i in range(3) if i != r["victim"]]
    print()
    print(f"gateway: {ROOMS} rooms x {MEMBERS_PER_ROOM} members through nginx "
          f"(hash $arg_room consistent) over 3 servers")
    print(f"gateway: rooms per server: {r['per_server']} (server {r['victim']} drained: "
          f"{', '.join(r['drained_rooms'])})")
    print(f"gateway: drained rooms moved to: "
          + ", ".join(f"{room} -> server {s_}" for room, s_ in sorted(r["moved_to"].items()))
          + f" (survivors {survivor_names})")
    print(f"gateway: drained server exited {r['exit_s']:.2f} s after SIGTERM")
    print(f"gateway: members back with frames after SIGTERM: p50 "
          f"{statistics.median(r['returns']):.2f} s, max {max(r['returns']):.2f} s "
          f"(n={len(r['returns'])}); whole room back: max {r['room_back']:.2f} s "
          f"(bound {RETURN_BOUND_S} s)")
    print(f"gateway: frames missed by the other servers' rooms: {r['missed']} "
          f"(tick gaps {r['gaps']}, tick slots the surviving servers skipped on their own grid: "
          f"{r['skipped']})")
    print(f"gateway: frames checked for room crossings: {r['frames']}, crossings: "
          f"{len(r['crossed'])}; whole test {time.monotonic() - began:.1f} s")
    assert not r["crossed"], r["crossed"][:5]
    assert r["missed"] == 0, f"the other servers' rooms missed {r['missed']} frames"
