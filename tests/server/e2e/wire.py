"""Just enough of the Embody v1 wire format (docs/protocol.md) for the server's tests: the binary
pose (type 1, 100 bytes) and the frame header and per-avatar id / last_seq of frames (type 2)."""
import json
import math
import struct

SUBPROTOCOL = "embody.v1"


def standing_pose(seq, t, x=0.0, z=0.0, height=1.65, valid=0b111):
    hmd = (x, height, z, 0.0, 0.0, 0.0, 1.0)
    left = (x - 0.25, 1.0, z - 0.15, 0.0, 0.0, 0.0, 1.0)
    right = (x + 0.25, 1.0, z - 0.15, 0.0, 0.0, 0.0, 1.0)
    return encode_pose(seq, t, valid, (hmd, left, right))


def encode_pose(seq, t, valid, devices):
    out = struct.pack("<BBBBId", 1, 1, valid, 0, seq, t)
    for d in devices:
        out += struct.pack("<7f", *d)
    assert len(out) == 100
    return out


def join(room, name="tester", token=None):
    m = {"type": "join", "version": 1, "room": room, "name": name,
         "profile": {"sex": "male", "mass_kg": 72}}
    if token is not None:
        m["token"] = token
    return json.dumps(m)


def parse_frame(data):
    """Returns (tick, server_time, [(avatar_id, last_seq), ...])."""
    version, kind, count, tick, server_time = struct.unpack_from("<BBHId", data, 0)
    assert version == 1 and kind == 2
    off = 16
    avatars = []
    for _ in range(count):
        avatar_id, last_seq, flags = struct.unpack_from("<HIB", data, off)
        size = 93 + (2 if flags & 0x10 else 0) + (12 if flags & 0x20 else 0)
        avatars.append((avatar_id, last_seq))
        off += size
    assert off == len(data), (off, len(data))
    return tick, server_time, avatars


NAN_POSE = encode_pose(1, 0.0, 0b111, ((0.0, math.nan, 0.0, 0, 0, 0, 1),
                                        (0.0, 1.0, 0.0, 0, 0, 0, 1),
                                        (0.0, 1.0, 0.0, 0, 0, 0, 1)))
NON_UNIT_POSE = encode_pose(1, 0.0, 0b111, ((0.0, 1.6, 0.0, 0, 0, 0, 2.0),
                                             (0.0, 1.0, 0.0, 0, 0, 0, 1),
                                             (0.0, 1.0, 0.0, 0, 0, 0, 1)))
