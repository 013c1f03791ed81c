"""Binary codecs: client -> server pose (type 1), server -> client frame (type 2).

Byte-for-byte the same as proto/src/binary.cpp. Decoded values are plain dicts in the shapes of
the golden vectors: a pose looks like its JSON form; a frame is
``{"type": "frame", "tick", "t", "avatars": [{"id", "last_seq", "root", "rotations", "feet",
["step_progress"], ["com", "cop"]}]}``.
"""

from __future__ import annotations

import math
import struct
from typing import Any

from .wire import (
    AVATAR_BASE_BYTES, BINARY_FRAME, BINARY_POSE, DEVICE_NAMES, FRAME_HEADER_BYTES, JOINT_COUNT,
    MAX_AVATARS_PER_FRAME, MAX_CLIENT_MESSAGE_BYTES, MAX_POSITION_ABS_M, MAX_SERVER_MESSAGE_BYTES,
    POSE_BINARY_BYTES, PROTOCOL_VERSION, ROTATION_BITS, UNIT_QUATERNION_TOLERANCE, DecodeError,
)

SQRT_HALF = 0.7071067811865476
CODE_MAX = 510
MAX_MM = 32000


def peek_binary_type(data: bytes) -> int:
    if len(data) < 2:
        raise DecodeError("truncated")
    if data[0] != PROTOCOL_VERSION:
        raise DecodeError("bad_version")
    if data[1] not in (BINARY_POSE, BINARY_FRAME):
        raise DecodeError("unknown_type")
    return data[1]


def _check_position(p) -> None:
    if not all(math.isfinite(c) for c in p):
        raise DecodeError("not_finite")
    if any(abs(c) > MAX_POSITION_ABS_M for c in p):
        raise DecodeError("out_of_range")


def _check_unit_quat(q) -> None:
    if not all(math.isfinite(c) for c in q):
        raise DecodeError("not_finite")
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
        raise DecodeError("non_unit_quaternion")


# ---- Pose ----

def decode_pose_binary(data: bytes) -> dict[str, Any]:
    if len(data) > MAX_CLIENT_MESSAGE_BYTES:
        raise DecodeError("oversized")
    if peek_binary_type(data) != BINARY_POSE:
        raise DecodeError("unexpected_type")
    if len(data) < POSE_BINARY_BYTES:
        raise DecodeError("truncated")
    if len(data) > POSE_BINARY_BYTES:
        raise DecodeError("trailing_bytes")
    mask, reserved, seq, t = struct.unpack_from("<BBId", data, 2)
    if reserved != 0 or mask & ~0x07:
        raise DecodeError("out_of_range")
    if not math.isfinite(t):
        raise DecodeError("not_finite")
    if t < 0:
        raise DecodeError("out_of_range")
    pose: dict[str, Any] = {"type": "pose", "seq": seq, "t": t}
    for i, name in enumerate(DEVICE_NAMES):
        if not (mask >> i) & 1:
            continue
        values = struct.unpack_from("<7f", data, 16 + 28 * i)
        p, q = list(values[:3]), list(values[3:])
        _check_position(p)
        _check_unit_quat(q)
        pose[name] = {"p": p, "q": q}
    return pose


def encode_pose_binary(pose: dict[str, Any]) -> bytes:
    """Encodes a pose dict (JSON shape). Raises ValueError on invalid values."""
    t = float(pose["t"])
    if not math.isfinite(t) or t < 0:
        raise ValueError("t")
    mask = 0
    devices = b""
    for i, name in enumerate(DEVICE_NAMES):
        d = pose.get(name)
        if d is None:
            devices += struct.pack("<7f", 0, 0, 0, 0, 0, 0, 1)
            continue
        try:
            _check_position(d["p"])
            _check_unit_quat(d["q"])
        except DecodeError as e:
            raise ValueError(f"{name}: {e.code}") from None
        mask |= 1 << i
        devices += struct.pack("<7f", *d["p"], *d["q"])
    return struct.pack("<BBBBId", PROTOCOL_VERSION, BINARY_POSE, mask, 0, pose["seq"], t) + devices


# ---- Rotations: smallest three ----

def quantize_rotation(q) -> int:
    c = [float(x) for x in q]
    norm = math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3])
    largest = 0
    for i in range(4):
        c[i] = c[i] / norm
        if abs(c[i]) > abs(c[largest]):
            largest = i
    sign = -1.0 if c[largest] < 0 else 1.0
    code = largest << 27
    shift = 18
    for i in range(4):
        if i == largest:
            continue
        scaled = sign * c[i] * 255.0 / SQRT_HALF
        v = min(CODE_MAX, max(0, math.floor(scaled + 0.5) + 255))
        code |= v << shift
        shift -= 9
    return code


def dequantize_rotation(code: int) -> list[float]:
    largest = (code >> 27) & 3
    c = [0.0, 0.0, 0.0, 0.0]
    shift = 18
    total = 0.0
    for i in range(4):
        if i == largest:
            continue
        v = (code >> shift) & 511
        shift -= 9
        if v > CODE_MAX:
            raise DecodeError("out_of_range")
        c[i] = (v - 255.0) * SQRT_HALF / 255.0
        total = total + c[i] * c[i]
    if total > 1.0:
        raise DecodeError("non_unit_quaternion")
    c[largest] = math.sqrt(1.0 - total)
    return c


# ---- Frame ----

def measure_avatar(a: dict[str, Any]) -> int:
    return AVATAR_BASE_BYTES + (2 if "step_progress" in a else 0) + (12 if "com" in a else 0)


def decode_frame(data: bytes) -> dict[str, Any]:
    if len(data) > MAX_SERVER_MESSAGE_BYTES:
        raise DecodeError("oversized")
    if peek_binary_type(data) != BINARY_FRAME:
        raise DecodeError("unexpected_type")
    if len(data) < FRAME_HEADER_BYTES:
        raise DecodeError("truncated")
    count, tick, t = struct.unpack_from("<HId", data, 2)
    if not math.isfinite(t):
        raise DecodeError("not_finite")
    if t < 0 or count > MAX_AVATARS_PER_FRAME:
        raise DecodeError("out_of_range")
    if len(data) - FRAME_HEADER_BYTES < count * AVATAR_BASE_BYTES:
        raise DecodeError("truncated")
    pos = FRAME_HEADER_BYTES
    avatars = []

    def need(n: int) -> None:
        if pos + n > len(data):
            raise DecodeError("truncated")

    for _ in range(count):
        need(13 + 80)
        avatar_id, last_seq, flags, *root = struct.unpack_from("<HIB3h", data, pos)
        pos += 13
        bits = int.from_bytes(data[pos:pos + 80], "little")
        pos += 80
        codes = [(bits >> (j * ROTATION_BITS)) & ((1 << ROTATION_BITS) - 1)
                 for j in range(JOINT_COUNT)]
        if bits >> (JOINT_COUNT * ROTATION_BITS):
            raise DecodeError("out_of_range")  # padding bits must be zero
        progress = debug = None
        if flags & 0x10:
            need(2)
            progress = struct.unpack_from("<2B", data, pos)
            pos += 2
        if flags & 0x20:
            need(12)
            debug = struct.unpack_from("<6h", data, pos)
            pos += 12
        left, right = flags & 3, (flags >> 2) & 3
        if avatar_id == 0 or flags & 0xC0 or left > 2 or right > 2:
            raise DecodeError("out_of_range")
        if any(c > MAX_MM or c < -MAX_MM for c in root):
            raise DecodeError("out_of_range")
        a: dict[str, Any] = {
            "id": avatar_id, "last_seq": last_seq, "root": [c / 1000.0 for c in root],
            "rotations": [dequantize_rotation(code) for code in codes], "feet": [left, right],
        }
        if progress is not None:
            a["step_progress"] = [progress[0] / 255.0, progress[1] / 255.0]
        if debug is not None:
            if any(c > MAX_MM or c < -MAX_MM for c in debug):
                raise DecodeError("out_of_range")
            a["com"] = [c / 1000.0 for c in debug[:3]]
            a["cop"] = [c / 1000.0 for c in debug[3:]]
        avatars.append(a)
    if pos != len(data):
        raise DecodeError("trailing_bytes")
    return {"type": "frame", "tick": tick, "t": t, "avatars": avatars}


def _mm(x: float) -> int:
    if not math.isfinite(x) or abs(x) > MAX_POSITION_ABS_M:
        raise ValueError("position")
    return math.floor(x * 1000.0 + 0.5)


def encode_frame(frame: dict[str, Any]) -> bytes:
    """Encodes a frame dict (tools and tests; the server encodes in C++)."""
    avatars = frame["avatars"]
    if len(avatars) > MAX_AVATARS_PER_FRAME:
        raise ValueError("too many avatars")
    out = bytearray(struct.pack("<BBHId", PROTOCOL_VERSION, BINARY_FRAME, len(avatars),
                                frame["tick"], frame["t"]))
    for a in avatars:
        flags = a["feet"][0] | (a["feet"][1] << 2)
        if "step_progress" in a:
            flags |= 0x10
        if "com" in a:
            flags |= 0x20
        out += struct.pack("<HIB3h", a["id"], a["last_seq"], flags, *(_mm(c) for c in a["root"]))
        bits = 0
        for j, q in enumerate(a["rotations"]):
            bits |= quantize_rotation(q) << (j * ROTATION_BITS)
        out += bits.to_bytes(80, "little")
        if "step_progress" in a:
            out += bytes(math.floor(min(1.0, max(0.0, p)) * 255.0 + 0.5) for p in a["step_progress"])
        if "com" in a:
            out += struct.pack("<6h", *(_mm(c) for c in [*a["com"], *a["cop"]]))
    return bytes(out)
