"""The asyncio client against a tiny in-process stand-in server (loopback, ephemeral port)."""

import asyncio

import websockets

from embody_client import (
    SUBPROTOCOL, EmbodyClient, decode_client_text, decode_pose_binary, encode_frame, encode_text,
)

SKELETON = [{"name": n, "parent": p, "offset": [0.0, 0.1, 0.0]} for n, p in zip(
    ("hips", "spine", "chest", "upperChest", "neck", "head", "leftShoulder", "leftUpperArm",
     "leftLowerArm", "leftHand", "rightShoulder", "rightUpperArm", "rightLowerArm", "rightHand",
     "leftUpperLeg", "leftLowerLeg", "leftFoot", "leftToes", "rightUpperLeg", "rightLowerLeg",
     "rightFoot", "rightToes"),
    (-1, 0, 1, 2, 3, 4, 3, 6, 7, 8, 3, 10, 11, 12, 0, 14, 15, 16, 0, 18, 19, 20))]


async def stand_in(ws):
    """Accepts a join, answers welcome, and echoes each pose's seq back in a frame."""
    join = decode_client_text(await ws.recv())
    assert join["type"] == "join"
    avatar = {"id": 1, "name": join["name"], "profile": join["profile"], "skeleton": SKELETON}
    await ws.send(encode_text({"type": "welcome", "version": 1, "avatar_id": 1,
                               "room": join["room"], "tick_rate_hz": 60, "t": 0.0,
                               "avatars": [avatar]}))
    async for message in ws:
        if isinstance(message, bytes):
            pose = decode_pose_binary(message)
            await ws.send(encode_frame({"type": "frame", "tick": pose["seq"], "t": 0.0, "avatars": [{
                "id": 1, "last_seq": pose["seq"], "root": pose["hmd"]["p"],
                "rotations": [[0.0, 0.0, 0.0, 1.0]] * 22, "feet": [0, 0]}]}))
        elif decode_client_text(message)["type"] == "leave":
            await ws.close(4900)


def test_client_joins_streams_poses_and_gets_its_sequence_back():
    async def scenario():
        async with websockets.serve(stand_in, "127.0.0.1", 0, subprotocols=[SUBPROTOCOL]) as server:
            port = server.sockets[0].getsockname()[1]
            async with EmbodyClient(f"ws://127.0.0.1:{port}", room="lobby", name="py") as c:
                assert c.avatar_id == 1
                assert c.welcome["avatars"][0]["skeleton"][5]["name"] == "head"
                for seq in range(1, 4):
                    await c.send_pose(seq, seq / 60, hmd=((0.0, 1.6, 0.0), (0.0, 0.0, 0.0, 1.0)))
                    frame = await c.next_frame()
                    assert frame["avatars"][0]["last_seq"] == seq
                    assert abs(frame["avatars"][0]["root"][1] - 1.6) < 0.001

    asyncio.run(asyncio.wait_for(scenario(), 20))


def test_endpoint_url_names_the_room_before_the_token():
    from embody_client import endpoint_url
    assert endpoint_url("ws://h:1/", room="lobby") == "ws://h:1/v1/avatar?room=lobby"
    assert endpoint_url("ws://h:1", "a.b.1.s", "r-2") == "ws://h:1/v1/avatar?room=r-2&token=a.b.1.s"
    assert endpoint_url("ws://h:1") == "ws://h:1/v1/avatar"


def test_should_reconnect_follows_the_specs_rule_for_each_close_code():
    from embody_client import should_reconnect
    assert should_reconnect(None) and should_reconnect(1001) and should_reconnect(1006)
    assert should_reconnect(1011) and should_reconnect(4102) and should_reconnect(4299)
    assert should_reconnect(4101) and should_reconnect(4200) and should_reconnect(4902)
    for code in (1000, 1002, 1007, 1008, 1009, 4001, 4008, 4099, 4900, 4901):
        assert not should_reconnect(code), code


def test_every_client_reconnects_after_the_same_close_codes():
    # The rule is data in proto/spec/wire.json; the web and C# clients are generated from it too
    # (their tests pin the same codes).
    import json
    import pathlib
    from embody_client import should_reconnect
    spec = json.loads((pathlib.Path(__file__).resolve().parents[3] / "proto/spec/wire.json")
                      .read_text())
    for member in spec["errors"]["close_code"]["members"]:
        assert should_reconnect(member["value"]) == member["reconnect"], member["name"]


def test_backoff_grows_to_its_cap_with_bounded_jitter_and_resets():
    import random
    from embody_client import Backoff
    b = Backoff(initial_s=0.25, max_s=2.0, factor=2.0, jitter=0.2, rng=random.Random(7))
    delays = [b.next() for _ in range(6)]
    for delay, nominal in zip(delays, (0.25, 0.5, 1.0, 2.0, 2.0, 2.0)):
        assert nominal * 0.8 <= delay <= nominal, (delay, nominal)
    b.reset()
    assert b.next() <= 0.25


def test_client_sends_the_room_in_the_url_and_rejoins_it_after_going_away():
    """The stand-in closes the first connection with 1001 (a draining server); the client
    reconnects with backoff to the same URL and room and streams again."""
    paths, joins = [], []

    async def handler(ws):
        paths.append(ws.request.path)
        join = decode_client_text(await ws.recv())
        joins.append(join["room"])
        avatar = {"id": len(joins), "name": join["name"], "profile": join["profile"],
                  "skeleton": SKELETON}
        await ws.send(encode_text({"type": "welcome", "version": 1, "avatar_id": len(joins),
                                   "room": join["room"], "tick_rate_hz": 60, "t": 0.0,
                                   "avatars": [avatar]}))
        if len(joins) == 1:
            await ws.close(1001, "server draining: reconnect and rejoin")
            return
        async for message in ws:
            if isinstance(message, bytes):
                pose = decode_pose_binary(message)
                await ws.send(encode_frame({"type": "frame", "tick": 1, "t": 0.0, "avatars": [{
                    "id": 2, "last_seq": pose["seq"], "root": pose["hmd"]["p"],
                    "rotations": [[0.0, 0.0, 0.0, 1.0]] * 22, "feet": [0, 0]}]}))

    async def scenario():
        from embody_client import Backoff, should_reconnect
        async with websockets.serve(handler, "127.0.0.1", 0, subprotocols=[SUBPROTOCOL]) as server:
            port = server.sockets[0].getsockname()[1]
            c = EmbodyClient(f"ws://127.0.0.1:{port}", room="attic", name="py")
            await c.connect()
            assert await asyncio.wait_for(c.wait_closed(), 5) == 1001
            assert should_reconnect(c.close_code)
            welcome = await c.reconnect(Backoff(initial_s=0.05, max_s=0.2), give_up_after_s=5)
            assert welcome["avatar_id"] == 2 and welcome["room"] == "attic"
            await c.send_pose(1, 0.1, hmd=((0.0, 1.6, 0.0), (0.0, 0.0, 0.0, 1.0)))
            assert (await c.next_frame())["avatars"][0]["last_seq"] == 1
            await c.close()
        assert paths == ["/v1/avatar?room=attic"] * 2
        assert joins == ["attic", "attic"]

    asyncio.run(asyncio.wait_for(scenario(), 20))
