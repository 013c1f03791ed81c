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
