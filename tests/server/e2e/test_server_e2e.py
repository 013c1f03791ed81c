"""End-to-end tests of embody-server on 127.0.0.1: the real binary, real WebSockets."""
import asyncio
import json
import os
import pathlib
import signal
import socket
import ssl
import subprocess
import time
import urllib.error
import urllib.request

import pytest
import websockets
from websockets.asyncio.client import connect

import wire

REPO = pathlib.Path(__file__).resolve().parents[3]


def run(coro):
    return asyncio.run(asyncio.wait_for(coro, timeout=30))


async def open_ws(server, path="/v1/avatar", **kw):
    kw.setdefault("subprotocols", [wire.SUBPROTOCOL])
    kw.setdefault("max_size", 1 << 20)
    return await connect(f"ws://127.0.0.1:{server.port}{path}", **kw)


async def recv_text(ws, want_type, timeout=5.0):
    deadline = time.monotonic() + timeout
    while True:
        m = await asyncio.wait_for(ws.recv(), max(0.01, deadline - time.monotonic()))
        if isinstance(m, str):
            msg = json.loads(m)
            if msg["type"] == want_type:
                return msg


async def recv_frame(ws, timeout=5.0):
    deadline = time.monotonic() + timeout
    while True:
        m = await asyncio.wait_for(ws.recv(), max(0.01, deadline - time.monotonic()))
        if isinstance(m, bytes):
            return wire.parse_frame(m)


async def closed_code(ws, timeout=5.0):
    try:
        while True:
            await asyncio.wait_for(ws.recv(), timeout)
    except websockets.exceptions.ConnectionClosed as e:
        return e.rcvd.code if e.rcvd else None


def test_join_gets_welcome_and_frames_carry_own_last_seq(start_server):
    s = start_server()

    async def body():
        ws = await open_ws(s)
        assert ws.subprotocol == wire.SUBPROTOCOL
        await ws.send(wire.join("alpha"))
        welcome = await recv_text(ws, "welcome")
        me = welcome["avatar_id"]
        assert welcome["tick_rate_hz"] == 60
        assert [a["id"] for a in welcome["avatars"]] == [me]
        for seq in range(1, 31):
            await ws.send(wire.standing_pose(seq, seq / 60))
            await asyncio.sleep(1 / 60)
        deadline = time.monotonic() + 3
        last = None
        while time.monotonic() < deadline:
            _, _, avatars = await recv_frame(ws)
            mine = dict(avatars).get(me)
            if mine == 30:
                last = mine
                break
        assert last == 30
        await ws.close()

    run(body())
    assert s.metrics()["embody_poses_accepted_total"] >= 30


def test_two_rooms_never_see_each_other(start_server):
    s = start_server()

    async def body():
        a = await open_ws(s)
        b = await open_ws(s)
        await a.send(wire.join("room-a", "a"))
        await b.send(wire.join("room-b", "b"))
        wa = await recv_text(a, "welcome")
        wb = await recv_text(b, "welcome")
        for seq in range(1, 20):
            await a.send(wire.standing_pose(seq, seq / 60, x=0.0))
            await b.send(wire.standing_pose(seq, seq / 60, x=3.0))
            await asyncio.sleep(1 / 60)
        seen_a, seen_b = set(), set()
        for _ in range(20):
            seen_a |= {i for i, _ in (await recv_frame(a))[2]}
            seen_b |= {i for i, _ in (await recv_frame(b))[2]}
        assert seen_a == {wa["avatar_id"]}
        assert seen_b == {wb["avatar_id"]}
        await a.close()
        await b.close()

    run(body())


def test_second_clients_join_and_leave_reach_the_first(start_server):
    s = start_server()

    async def body():
        first = await open_ws(s)
        await first.send(wire.join("lobby", "first"))
        await recv_text(first, "welcome")
        second = await open_ws(s)
        await second.send(wire.join("lobby", "second"))
        w2 = await recv_text(second, "welcome")
        assert len(w2["avatars"]) == 2
        joined = await recv_text(first, "avatar_joined")
        assert joined["avatar"]["id"] == w2["avatar_id"]
        assert joined["avatar"]["name"] == "second"
        await second.send(json.dumps({"type": "leave"}))
        assert await closed_code(second) == 4900
        left = await recv_text(first, "avatar_left")
        assert left["id"] == w2["avatar_id"]
        await first.close()

    run(body())


def test_invalid_poses_are_rejected_counted_and_persistent_offenders_closed(start_server):
    s = start_server("--pose-rate-hz", "1000", "--pose-burst", "1000")

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("bad"))
        me = (await recv_text(ws, "welcome"))["avatar_id"]
        await ws.send(wire.NAN_POSE)
        await ws.send(wire.NON_UNIT_POSE)
        await ws.send(b"\x01\x01" + b"\x00" * 10)  # truncated
        await ws.send(wire.standing_pose(7, 0.1))
        await ws.send(wire.standing_pose(8, 0.2, x=20.0))  # 20 m in a few ms: a jump
        err = await recv_text(ws, "error")
        assert err["code"] == "bad_pose"
        # The valid pose (7) got through; the jump (8) did not.
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline:
            seqs = dict((await recv_frame(ws))[2])
            if seqs.get(me) == 7:
                break
        else:
            pytest.fail("valid pose never applied")
        await asyncio.sleep(0.2)
        assert dict((await recv_frame(ws))[2]).get(me) == 7
        m = s.metrics()
        assert m['embody_poses_rejected_total{reason="not_finite"}'] == 1
        assert m['embody_poses_rejected_total{reason="non_unit_quaternion"}'] == 1
        assert m['embody_poses_rejected_total{reason="truncated"}'] == 1
        assert m['embody_poses_rejected_total{reason="jump"}'] == 1
        for _ in range(130):
            await ws.send(wire.NAN_POSE)
        assert await closed_code(ws) == 4007

    run(body())


def test_pose_rate_limit_drops_and_counts(start_server):
    s = start_server()

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("fast"))
        await recv_text(ws, "welcome")
        for seq in range(1, 201):  # 200 poses at once: burst 30, 120/s
            await ws.send(wire.standing_pose(seq, seq / 1000))
        await recv_text(ws, "error")
        await ws.close()

    run(body())
    assert s.metrics()['embody_poses_rejected_total{reason="rate_limited"}'] >= 100


def test_oversized_message_closes_with_1009(start_server):
    s = start_server()

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("big"))
        await recv_text(ws, "welcome")
        await ws.send(b"\x01" * 5000)  # read_message_max is 4096
        assert await closed_code(ws) == 1009

    run(body())
    assert s.metrics()['embody_closes_total{code="1009"}'] == 1


def test_never_reading_client_is_disconnected_while_others_keep_frame_rate(start_server):
    s = start_server("--demo", "20", "--demo-room", "busy", "--stall-timeout-ms", "1000",
                     "--send-buffer-bytes", "16384")
    # A raw client that joins and then never reads, with a tiny receive buffer.
    raw = socket.socket()
    raw.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    raw.connect(("127.0.0.1", s.port))
    raw.sendall(b"GET /v1/avatar HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
                b"Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                b"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: embody.v1\r\n\r\n")
    time.sleep(0.2)
    payload = wire.join("busy", "sleeper").encode()
    mask = b"\x01\x02\x03\x04"
    masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
    raw.sendall(bytes([0x81, 0x80 | len(payload)]) + mask + masked)

    async def healthy():
        ws = await open_ws(s)
        await ws.send(wire.join("busy", "healthy"))
        await recv_text(ws, "welcome")
        count, start = 0, time.monotonic()
        while time.monotonic() - start < 5.0:
            await recv_frame(ws)
            count += 1
        await ws.close()
        return count / (time.monotonic() - start)

    ticks_before = s.metrics()["embody_ticks_total"]
    rate = run(healthy())
    ticks = s.metrics()["embody_ticks_total"] - ticks_before
    # The healthy client gets every frame the server produced (one per tick run); on a quiet
    # machine that is 60 Hz. Ticks the machine could not run (overload) are not the client's loss.
    print(f"healthy client: {rate:.1f} frames/s while the server ran {ticks} ticks")
    assert rate * 5.0 >= 0.9 * (ticks - 2 * 60 * 0.5), (rate, ticks)
    assert rate >= 30, rate
    deadline = time.time() + 5
    while time.time() < deadline and s.metrics().get('embody_closes_total{code="4101"}', 0) < 1:
        time.sleep(0.1)
    assert s.metrics().get('embody_closes_total{code="4101"}', 0) == 1
    # The server dropped the TCP connection: draining the socket reaches its end.
    raw.settimeout(5)
    try:
        while raw.recv(65536):
            pass
    except ConnectionResetError:
        pass
    raw.close()
    rooms = json.loads(s.http("/v1/rooms")[1])
    assert rooms["avatar_count"] == 20  # the sleeper left, the bots stayed


def _raw_sleeper(port, room):
    """A client that joins `room` and then never reads, with a tiny receive buffer."""
    raw = socket.socket()
    raw.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    raw.connect(("127.0.0.1", port))
    raw.sendall(b"GET /v1/avatar HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
                b"Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                b"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: embody.v1\r\n\r\n")
    time.sleep(0.2)
    payload = wire.join(room, "sleeper").encode()
    mask = b"\x01\x02\x03\x04"
    masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
    raw.sendall(bytes([0x81, 0x80 | len(payload)]) + mask + masked)
    return raw


@pytest.mark.parametrize("io_threads", ["1", "2"])
def test_room_fanout_gives_each_member_its_own_rooms_frame_and_a_sleeper_blocks_no_one(
        start_server, io_threads):
    # The server hands each room's frame to the network threads once per room (not per member);
    # with two network threads the members of one room live on both. Each healthy member must get
    # every frame of its own room (and no other room's), while a member of room A that never reads
    # is cut off (4101) without slowing anyone down.
    s = start_server("--io-threads", io_threads, "--stall-timeout-ms", "1000",
                     "--send-buffer-bytes", "16384")
    raw = _raw_sleeper(s.port, "room-a")  # first in room A: it takes id 1 there
    seq_base = {"room-a": 1, "room-b": 1_000_000}  # tells the rooms' poses apart in frames

    async def member(room, k, joined, start):
        ws = await open_ws(s)
        await ws.send(wire.join(room, f"{room}-{k}"))
        welcome = await recv_text(ws, "welcome")
        joined[room].add(welcome["avatar_id"])
        await start.wait()
        frames, ticks, foreign, ids_seen = 0, [], 0, set()

        async def send():
            for i in range(5 * 60):
                await ws.send(wire.standing_pose(seq_base[room] + i, i / 60, x=0.5 * k))
                await asyncio.sleep(1 / 60)

        sender = asyncio.create_task(send())
        t0 = time.monotonic()
        while time.monotonic() - t0 < 4.5:
            tick, _, avatars = await recv_frame(ws)
            frames += 1
            ticks.append(tick)
            for avatar_id, last_seq in avatars:
                ids_seen.add(avatar_id)
                from_room_b = last_seq >= seq_base["room-b"]
                if from_room_b != (room == "room-b"):
                    foreign += 1
        elapsed = time.monotonic() - t0
        sender.cancel()
        await ws.close()
        return room, frames / elapsed, ticks, foreign, ids_seen

    async def body():
        joined = {"room-a": set(), "room-b": set()}
        start = asyncio.Event()
        tasks = [asyncio.create_task(member(room, k, joined, start))
                 for room in ("room-a", "room-b") for k in range(3)]
        while sum(len(v) for v in joined.values()) < 6:
            await asyncio.sleep(0.05)
        start.set()
        return joined, await asyncio.gather(*tasks)

    ticks_before = s.metrics()["embody_ticks_total"]
    joined, results = run(body())
    ticks = s.metrics()["embody_ticks_total"] - ticks_before
    assert 1 not in joined["room-a"]  # the sleeper holds id 1 in room A
    for room, rate, seen_ticks, foreign, ids_seen in results:
        print(f"{room}: {rate:.1f} frames/s, ids {sorted(ids_seen)}; server ran {ticks} ticks")
        assert foreign == 0, (room, foreign)  # never another room's avatars
        # Only posting members are in frames: exactly the room's healthy members.
        assert ids_seen == joined[room], (room, ids_seen, joined[room])
        assert seen_ticks == sorted(seen_ticks)  # in order
        gaps = sum(b - a - 1 for a, b in zip(seen_ticks, seen_ticks[1:]))
        assert gaps <= 0.1 * len(seen_ticks), (room, gaps, len(seen_ticks))
        assert rate >= 30, (room, rate)
    deadline = time.time() + 5
    while time.time() < deadline and s.metrics().get('embody_closes_total{code="4101"}', 0) < 1:
        time.sleep(0.1)
    assert s.metrics().get('embody_closes_total{code="4101"}', 0) == 1
    raw.close()


def test_bad_token_is_refused_at_the_handshake(start_server, server_binary):
    secret = "test-secret-0123456789"
    s = start_server("--token-secret", secret)
    good = subprocess.run([server_binary, "--token-secret", secret, "--make-token", "vip,alice,600"],
                          capture_output=True, text=True, check=True).stdout.strip()
    forged = good[:-2] + ("AA" if not good.endswith("AA") else "BB")

    async def body():
        with pytest.raises(websockets.exceptions.InvalidStatus) as e:
            await open_ws(s, path=f"/v1/avatar?token={forged}")
        assert e.value.response.status_code == 401
        ok = await open_ws(s, path=f"/v1/avatar?token={good}")
        await ok.send(wire.join("vip", "alice"))
        await recv_text(ok, "welcome")
        await ok.close()
        # A token for another room, or none at all, is refused at join with 4001.
        other = await open_ws(s, path=f"/v1/avatar?token={good}")
        await other.send(wire.join("elsewhere", "alice"))
        assert await closed_code(other) == 4001
        none = await open_ws(s)
        await none.send(wire.join("vip", "mallory"))
        assert await closed_code(none) == 4001

    run(body())
    assert s.metrics()['embody_handshakes_refused_total{reason="token_bad_signature"}'] == 1


def test_a_second_connection_of_the_same_token_user_replaces_the_first_with_4901(
        start_server, server_binary):
    secret = "test-secret-0123456789"
    s = start_server("--token-secret", secret)

    def token(user):
        return subprocess.run([server_binary, "--token-secret", secret, "--make-token",
                               f"vip,{user},600"], capture_output=True, text=True,
                              check=True).stdout.strip()

    alice, bob = token("alice"), token("bob")

    async def body():
        first = await open_ws(s, path=f"/v1/avatar?token={alice}")
        await first.send(wire.join("vip", "alice on the laptop"))
        first_id = (await recv_text(first, "welcome"))["avatar_id"]
        other = await open_ws(s, path=f"/v1/avatar?token={bob}")
        await other.send(wire.join("vip", "bob"))
        await recv_text(other, "welcome")
        # Alice again, from a headset: the laptop's connection is closed with 4901, Bob's is not.
        second = await open_ws(s, path=f"/v1/avatar?token={alice}")
        await second.send(wire.join("vip", "alice in the headset"))
        second_id = (await recv_text(second, "welcome"))["avatar_id"]
        assert await closed_code(first) == 4901
        assert second_id != first_id
        # Bob sees the old avatar leave, and keeps receiving frames with the new one in them.
        left = await recv_text(other, "avatar_left")
        assert left["id"] == first_id
        for seq in range(1, 21):
            await second.send(wire.standing_pose(seq, seq / 60))
            await asyncio.sleep(1 / 60)
        deadline = time.monotonic() + 3
        ids = set()
        while second_id not in ids and time.monotonic() < deadline:
            _, _, avatars = await recv_frame(other)
            ids = {avatar_id for avatar_id, _ in avatars}
        assert second_id in ids and first_id not in ids
        # The replacement holds the user now: closing it frees the user for a third connection,
        # which replaces nobody.
        await second.close()
        third = await open_ws(s, path=f"/v1/avatar?token={alice}")
        await third.send(wire.join("vip", "alice again"))
        await recv_text(third, "welcome")
        await asyncio.sleep(0.2)
        assert other.close_code is None
        await third.close()
        await other.close()

    run(body())
    assert s.metrics()['embody_closes_total{code="4901"}'] == 1


def test_bad_origin_is_refused_at_the_handshake(start_server):
    s = start_server("--allowed-origin", "https://viewer.example")

    async def body():
        with pytest.raises(websockets.exceptions.InvalidStatus) as e:
            await open_ws(s, origin="https://evil.example")
        assert e.value.response.status_code == 403
        ok = await open_ws(s, origin="https://viewer.example")
        await ok.close()

    run(body())
    assert s.metrics()['embody_handshakes_refused_total{reason="origin"}'] == 1


def test_sigterm_closes_clients_with_1001_and_exits(start_server):
    s = start_server("--demo", "2")

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("demo", "watcher"))
        await recv_text(ws, "welcome")
        t0 = time.monotonic()
        s.proc.send_signal(signal.SIGTERM)
        code = await closed_code(ws)
        return code, time.monotonic() - t0

    code, took = run(body())
    assert code == 1001
    assert took < 2.0
    assert s.proc.wait(timeout=5) == 0


def test_recorded_session_replays_to_identical_frames(start_server, server_binary, tmp_path):
    s = start_server("--record", str(tmp_path), "--demo", "3", "--demo-room", "rec")

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("rec", "human"))
        await recv_text(ws, "welcome")
        for seq in range(1, 61):
            await ws.send(wire.standing_pose(seq, seq / 60, z=-0.01 * seq))
            await asyncio.sleep(1 / 60)
        await ws.send(json.dumps({"type": "calibrate", "mass_kg": 80}))
        for seq in range(61, 91):
            await ws.send(wire.standing_pose(seq, seq / 60, z=-0.6))
            await asyncio.sleep(1 / 60)
        await ws.close()

    run(body())
    s.stop()
    files = list(tmp_path.glob("rec-*.embrec"))
    assert len(files) == 1
    # The replay solves with the gait the recording server ran: the match gait's database from the
    # same clips (conftest gives every server --mocap-dir data/mocap).
    out = subprocess.run([server_binary, "--replay", str(files[0]), "--replay-frames-out",
                          str(tmp_path / "frames.bin"), "--mocap-dir", str(REPO / "data/mocap")],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "mismatches=0" in out.stdout
    ticks = int(out.stdout.split("ticks=")[1].split()[0])
    assert ticks > 100


def test_http_endpoints(start_server, tmp_path):
    (tmp_path / "index.html").write_text("<p>viewer</p>")
    s = start_server("--web-root", str(tmp_path))
    assert s.http("/healthz") == (200, "ok\n")
    assert s.http("/readyz")[0] == 200
    assert s.http("/")[1] == "<p>viewer</p>"
    assert s.http("/../etc/passwd")[0] == 404
    assert json.loads(s.http("/v1/rooms")[1])["room_count"] == 0
    assert "embody_tick_duration_seconds_bucket" in s.http("/metrics")[1]


def test_demo_bots_send_frames_at_the_tick_rate(start_server):
    s = start_server("--demo", "6")

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("demo", "viewer"))
        await recv_text(ws, "welcome")
        await recv_frame(ws)
        count, start = 0, time.monotonic()
        ids = set()
        while time.monotonic() - start < 3.0:
            ids |= {i for i, _ in (await recv_frame(ws))[2]}
            count += 1
        await ws.close()
        return count / (time.monotonic() - start), ids

    before = s.metrics()
    rate, ids = run(body())
    after = s.metrics()
    ran = after["embody_ticks_total"] - before["embody_ticks_total"]
    skipped = after["embody_ticks_skipped_total"] - before["embody_ticks_skipped_total"]
    print(f"demo frame rate: {rate:.2f} Hz (ticks run {ran:.0f}, skipped for overload {skipped:.0f})")
    assert rate <= 63
    if skipped == 0:
        assert rate >= 57
    else:  # an overloaded machine: the client still receives every frame the server produced
        assert rate >= 30
    assert len(ids) == 6  # the viewer sent no pose: only the bots are solved


def test_tls_with_a_self_signed_certificate(start_server, tmp_path):
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=127.0.0.1", "-keyout", str(key), "-out", str(cert)],
                   check=True, capture_output=True)
    s = start_server("--tls-cert", str(cert), "--tls-key", str(key))
    ctx = ssl.create_default_context(cafile=str(cert))
    ctx.check_hostname = False

    async def body():
        ws = await connect(f"wss://127.0.0.1:{s.port}/v1/avatar", ssl=ctx,
                           subprotocols=[wire.SUBPROTOCOL])
        await ws.send(wire.join("secure"))
        await recv_text(ws, "welcome")
        await ws.send(wire.standing_pose(1, 0.0))
        await recv_frame(ws)
        await ws.close()

    run(body())


def test_public_listen_without_secret_is_refused(server_binary):
    out = subprocess.run([server_binary, "--listen", "0.0.0.0", "--port", "0"],
                         capture_output=True, text=True, timeout=10)
    assert out.returncode == 2
    assert "without --token-secret" in out.stderr


def test_help_lists_every_option(server_binary):
    out = subprocess.run([server_binary, "--help"], capture_output=True, text=True, timeout=10)
    assert out.returncode == 0
    for flag in ("--tick-hz", "--token-secret", "--tls-cert", "--record", "--replay", "--demo",
                 "--allowed-origin", "--read-message-max", "--stall-timeout-ms"):
        assert flag in out.stdout


def test_no_join_within_the_timeout_closes_4005_and_no_pose_closes_4902(start_server):
    s = start_server("--join-timeout-s", "1", "--idle-timeout-s", "1")

    async def body():
        silent = await open_ws(s)
        t0 = time.monotonic()
        assert await closed_code(silent) == 4005
        assert time.monotonic() - t0 < 3.5
        idle = await open_ws(s)
        await idle.send(wire.join("quiet"))
        await recv_text(idle, "welcome")
        assert await closed_code(idle) == 4902

    run(body())


def test_undecodable_control_messages_get_errors_then_close_4000(start_server):
    s = start_server()

    async def body():
        ws = await open_ws(s)
        await ws.send("not json")
        err = await recv_text(ws, "error")
        assert err["code"] == "bad_message"
        for _ in range(25):
            await ws.send('{"type":"no_such_type"}')
        assert await closed_code(ws) == 4000

    run(body())


def test_a_second_join_gets_already_joined_then_close_4006(start_server):
    s = start_server()

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("twice"))
        await recv_text(ws, "welcome")
        await ws.send(wire.join("twice"))
        err = await recv_text(ws, "error")
        assert err["code"] == "already_joined"
        assert await closed_code(ws) == 4006

    run(body())
    m = s.metrics()
    assert m['embody_closes_total{code="4006"}'] == 1
    assert m['embody_control_messages_rejected_total{reason="already_joined"}'] == 1


def test_an_upgrade_without_the_subprotocol_is_refused_with_400(start_server):
    s = start_server()

    async def body():
        for offered in (None, ["embody.v2"]):
            with pytest.raises(websockets.exceptions.InvalidStatus) as refused:
                await open_ws(s, subprotocols=offered)
            assert refused.value.response.status_code == 400
        ws = await open_ws(s)  # offering embody.v1 still works
        assert ws.subprotocol == wire.SUBPROTOCOL
        await ws.close()

    run(body())
    assert s.metrics()['embody_handshakes_refused_total{reason="subprotocol"}'] == 2


def test_invalid_utf8_text_closes_1007_and_binary_garbage_is_a_bad_pose(start_server):
    s = start_server("--pose-rate-hz", "1000", "--pose-burst", "1000")

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("utf8"))
        await recv_text(ws, "welcome")
        await ws.send(b'{"type":"ping","t":1,"x":"\xff"}', text=True)
        assert await closed_code(ws) == 1007

        ws = await open_ws(s)
        await ws.send(wire.join("garbage"))
        await recv_text(ws, "welcome")
        await ws.send(b"hello")
        err = await recv_text(ws, "error")
        assert (err["code"], err["message"]) == ("bad_pose", "bad_version")
        for _ in range(119):
            await ws.send(b"hello")
        assert await closed_code(ws) == 4007

    run(body())
    m = s.metrics()
    assert m['embody_closes_total{code="1007"}'] == 1
    assert m['embody_closes_total{code="4007"}'] == 1
    assert m['embody_poses_rejected_total{reason="bad_version"}'] == 120
    assert 'embody_closes_total{code="4000"}' not in m


def test_pings_have_their_own_budget_and_never_spend_the_poses(start_server):
    s = start_server()

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("pinger"))
        await recv_text(ws, "welcome")
        for _ in range(15):  # within the control burst (20, the join included)
            await ws.send('{"type":"ping","t":1.5}')
        for seq in range(1, 31):  # the whole pose burst (30), right after the pings
            await ws.send(wire.standing_pose(seq, seq / 1000))
        for _ in range(15):
            await recv_text(ws, "pong")
        await asyncio.sleep(0.2)
        m = s.metrics()
        assert m["embody_poses_accepted_total"] == 30
        assert 'embody_poses_rejected_total{reason="rate_limited"}' not in m
        for _ in range(5000):  # a ping flood still ends the session, on the control budget
            await ws.send('{"type":"ping","t":1.5}')
        assert await closed_code(ws) == 4100

    run(body())
    m = s.metrics()
    assert m['embody_control_messages_rejected_total{reason="rate_limited"}'] >= 30
    assert 'embody_poses_rejected_total{reason="rate_limited"}' not in m


def test_a_web_root_symlink_out_of_the_root_is_refused(start_server, tmp_path):
    root = tmp_path / "root"
    root.mkdir()
    (root / "index.html").write_text("<p>viewer</p>")
    (tmp_path / "secret.txt").write_text("secret")
    (root / "leak.txt").symlink_to(tmp_path / "secret.txt")
    (root / "up").symlink_to(tmp_path)
    s = start_server("--web-root", str(root))
    assert s.http("/index.html") == (200, "<p>viewer</p>")
    assert s.http("/leak.txt")[0] == 404
    assert s.http("/up/secret.txt")[0] == 404
    assert s.metrics()['embody_http_refused_total{reason="outside_root"}'] == 2


def free_port():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_with_tokens_rooms_need_a_token_and_metrics_live_on_their_own_port(start_server,
                                                                          server_binary):
    secret = "e2e-secret"
    metrics_port = free_port()
    s = start_server("--token-secret", secret, "--metrics-listen", f"127.0.0.1:{metrics_port}")

    def token(room):  # one user per room: a second connection of one user would replace the first
        out = subprocess.run([server_binary, "--token-secret", secret, "--make-token",
                              f"{room},user-{room},600"], capture_output=True, text=True,
                             check=True)
        return out.stdout.strip()

    async def body():
        ws = await open_ws(s, path="/v1/avatar?token=" + token("lobby"))
        await ws.send(wire.join("lobby", name="Ana"))
        await recv_text(ws, "welcome")
        other = await open_ws(s, path="/v1/avatar?token=" + token("attic"))
        await other.send(wire.join("attic", name="Bo"))
        await recv_text(other, "welcome")

        assert s.http("/healthz") == (200, "ok\n")
        assert s.http("/v1/rooms")[0] == 401
        assert s.http("/v1/rooms", {"Authorization": "Bearer nonsense"})[0] == 401
        status, text = s.http("/v1/rooms", {"Authorization": "Bearer " + token("lobby")})
        assert status == 200
        rooms = json.loads(text)
        assert [r["room"] for r in rooms["rooms"]] == ["lobby"]
        assert rooms["rooms"][0]["avatars"][0]["name"] == "Ana"
        assert s.http("/metrics")[0] == 404  # not on the public port

        base = f"http://127.0.0.1:{metrics_port}"
        with urllib.request.urlopen(base + "/metrics", timeout=5) as r:
            text = r.read().decode()
        assert 'embody_http_refused_total{reason="rooms_token_missing"} 1' in text
        assert 'embody_http_refused_total{reason="rooms_token_malformed"} 1' in text
        assert 'embody_http_refused_total{reason="metrics_not_public"} 1' in text
        with urllib.request.urlopen(base + "/healthz", timeout=5) as r:
            assert r.status == 200
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(base + "/v1/rooms", timeout=5)
        assert refused.value.code == 404  # the metrics port serves metrics and health only
        await ws.close()
        await other.close()

    run(body())


async def raw_upgrade(port):
    """Opens a TCP connection and completes the WebSocket handshake without joining. Returns the
    (reader, writer) pair, or None when the server refused the connection."""
    try:
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        writer.write(b"GET /v1/avatar HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
                     b"Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                     b"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: embody.v1\r\n\r\n")
        await writer.drain()
        status = await asyncio.wait_for(reader.readline(), 5)
    except (ConnectionError, asyncio.TimeoutError, OSError):
        return None
    if not status.startswith(b"HTTP/1.1 101"):
        writer.close()
        return None
    return reader, writer


def test_idle_unjoined_sockets_are_capped_and_a_healthy_client_keeps_its_frames(start_server):
    metrics_port = free_port()  # the metrics port is not capped: the main one is full here
    s = start_server("--max-pending-per-address", "50", "--max-pending", "100",
                     "--join-timeout-s", "30", "--metrics-listen", f"127.0.0.1:{metrics_port}")

    async def body():
        ws = await open_ws(s)
        await ws.send(wire.join("healthy"))
        me = (await recv_text(ws, "welcome"))["avatar_id"]
        stop = asyncio.Event()

        async def stream_poses():
            seq = 0
            while not stop.is_set():
                seq += 1
                await ws.send(wire.standing_pose(seq, seq / 60))
                await asyncio.sleep(1 / 60)

        gaps = []

        async def read_frames():
            last = None
            while not stop.is_set():
                _, _, avatars = await recv_frame(ws)
                now = time.monotonic()
                if me in dict(avatars):
                    if last is not None:
                        gaps.append(now - last)
                    last = now

        tasks = [asyncio.create_task(stream_poses()), asyncio.create_task(read_frames())]
        await asyncio.sleep(0.5)
        held = await asyncio.gather(*(raw_upgrade(s.port) for _ in range(300)))
        accepted = [h for h in held if h is not None]
        await asyncio.sleep(2.0)
        m = s.metrics(port=metrics_port)
        stop.set()
        await asyncio.wait(tasks, timeout=2)
        for _, writer in accepted:
            writer.close()
        await ws.close()
        return accepted, gaps, m

    accepted, gaps, m = run(body())
    assert len(accepted) == 50, len(accepted)
    assert m["embody_pending_connections"] == 50
    assert m['embody_handshakes_refused_total{reason="pending_per_address"}'] == 250
    assert len(gaps) > 100
    gaps.sort()
    p99 = gaps[int(len(gaps) * 0.99)]
    print(f"healthy client: {len(gaps)} frame gaps, p99 {p99 * 1000:.1f} ms, "
          f"max {gaps[-1] * 1000:.1f} ms")
    # Bounds for a shared, loaded 2-core machine: a quiet one shows p99 ≈ 17 ms (one tick).
    assert p99 < 0.1, f"p99 frame gap {p99 * 1000:.0f} ms"
    assert gaps[-1] < 0.5, f"largest frame gap {gaps[-1] * 1000:.0f} ms"
    deadline = time.time() + 5
    while time.time() < deadline and s.metrics(metrics_port)["embody_pending_connections"] != 0:
        time.sleep(0.05)
    assert s.metrics(metrics_port)["embody_pending_connections"] == 0


# protocol.md §1, "The room in the URL": ?room= is checked at the upgrade (an identifier; with
# tokens, the token's room) and binds the connection: a join for another room gets room_mismatch
# and 4008, a join for the URL's room is welcomed.
def test_room_in_the_url_is_checked_at_the_upgrade_and_binds_the_join(start_server, server_binary):
    secret = "test-secret-0123456789"
    s = start_server("--token-secret", secret)
    token = subprocess.run([server_binary, "--token-secret", secret, "--make-token", "vip,alice,600"],
                           capture_output=True, text=True, check=True).stdout.strip()

    async def body():
        for bad in ("/v1/avatar?room=", "/v1/avatar?room=no%20spaces", "/v1/avatar?room=a.b"):
            with pytest.raises(websockets.exceptions.InvalidStatus) as e:
                await open_ws(s, path=bad)
            assert e.value.response.status_code == 400, bad
        with pytest.raises(websockets.exceptions.InvalidStatus) as e:
            await open_ws(s, path=f"/v1/avatar?room=attic&token={token}")
        assert e.value.response.status_code == 401, "a token signed for another room"

        ws = await open_ws(s, path=f"/v1/avatar?room=vip&token={token}")
        await ws.send(wire.join("attic", "alice"))
        error = await recv_text(ws, "error")
        assert error["code"] == "room_mismatch", error
        assert await closed_code(ws) == 4008

        ws = await open_ws(s, path=f"/v1/avatar?room=vip&token={token}")
        await ws.send(wire.join("vip", "alice"))
        welcome = await recv_text(ws, "welcome")
        assert welcome["room"] == "vip"
        await ws.close()

    run(body())
    metrics = s.metrics()
    assert metrics['embody_handshakes_refused_total{reason="room"}'] == 3
    assert metrics['embody_closes_total{code="4008"}'] == 1
