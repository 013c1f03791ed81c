"""Binary codecs: client -> server pose (type 1), server -> client frame (type 2).

Byte-for-byte the same as proto/src/binary.cpp. As in C++, each layout has one serialize function
over a raw "wire" record that serves writing, reading and measuring (``stream.py``), so encode and
decode cannot drift apart; converting between the wire record and the public message does the
quantisation and validation. Decoded values are plain dicts in the shapes of the golden vectors: a
pose looks like its JSON form; a frame is ``{"type": "frame", "tick", "t", "avatars": [{"id",
"last_seq", "root", "rotations", "feet", ["step_progress"], ["com", "cop"]}]}``.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from typing import Any

from .stream import Measurer, Reader, Writer
from .wire import (
    AVATAR_BASE_BYTES, BINARY_FRAME, BINARY_POSE, DEVICE_NAMES, FRAME_FLAG_DEBUG,
    FRAME_FLAG_RESERVED, FRAME_FLAG_STEP_PROGRESS, FRAME_FOOT_STATE_BITS, FRAME_HEADER_BYTES,
    JOINT_COUNT, MAX_AVATARS_PER_FRAME, MAX_CLIENT_MESSAGE_BYTES, MAX_POSITION_ABS_M,
    MAX_POSITION_MM, MAX_SERVER_MESSAGE_BYTES, POSE_BINARY_BYTES, POSE_VALID_MASK_BITS,
    PROTOCOL_VERSION, ROTATION_BITS, ROTATION_CODE_CENTER, ROTATION_CODE_MAX,
    ROTATION_COMPONENT_BITS, ROTATION_INDEX_BITS, STEP_PROGRESS_CODE_MAX,
    UNIT_QUATERNION_TOLERANCE, DecodeError,
)

SQRT_HALF = 0.7071067811865476
CODE_CENTER = float(ROTATION_CODE_CENTER)
FOOT_MASK = (1 << FRAME_FOOT_STATE_BITS) - 1
DEVICE_FLOATS = 7  # f32 position x y z, then f32 orientation x y z w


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


# ---- Pose: type 1, 100 bytes ----
# 0 u8 version | 1 u8 type | 2 u8 valid_mask | 3 u8 reserved (0) | 4 u32 seq | 8 f64 client time
# 16 + 28*i: device i (hmd, left, right): f32 px py pz, f32 qx qy qz qw

@dataclass
class _WirePose:
    version: int = 0
    type: int = 0
    mask: int = 0
    reserved: int = 0
    seq: int = 0
    t: float = 0.0
    devices: list[list[float]] = field(
        default_factory=lambda: [[0.0] * DEVICE_FLOATS for _ in DEVICE_NAMES])


def _serialize_pose(s, w: _WirePose) -> None:
    w.version = s.u8(w.version)
    w.type = s.u8(w.type)
    w.mask = s.u8(w.mask)
    w.reserved = s.u8(w.reserved)
    w.seq = s.u32(w.seq)
    w.t = s.f64(w.t)
    for d in w.devices:
        for k in range(DEVICE_FLOATS):
            d[k] = s.f32(d[k])


def decode_pose_binary(data: bytes) -> dict[str, Any]:
    if len(data) > MAX_CLIENT_MESSAGE_BYTES:
        raise DecodeError("oversized")
    if peek_binary_type(data) != BINARY_POSE:
        raise DecodeError("unexpected_type")
    if len(data) < POSE_BINARY_BYTES:
        raise DecodeError("truncated")
    if len(data) > POSE_BINARY_BYTES:
        raise DecodeError("trailing_bytes")
    w = _WirePose()
    s = Reader(data)
    _serialize_pose(s, w)
    if s.error:
        raise DecodeError(s.error)
    if w.reserved != 0 or w.mask & ~POSE_VALID_MASK_BITS:
        raise DecodeError("out_of_range")
    if not math.isfinite(w.t):
        raise DecodeError("not_finite")
    if w.t < 0:
        raise DecodeError("out_of_range")
    pose: dict[str, Any] = {"type": "pose", "seq": w.seq, "t": w.t}
    for i, name in enumerate(DEVICE_NAMES):
        if not (w.mask >> i) & 1:
            continue
        p, q = w.devices[i][:3], w.devices[i][3:]
        _check_position(p)
        _check_unit_quat(q)
        pose[name] = {"p": p, "q": q}
    return pose


def encode_pose_binary(pose: dict[str, Any]) -> bytes:
    """Encodes a pose dict (JSON shape). Raises ValueError on invalid values."""
    t = float(pose["t"])
    if not math.isfinite(t) or t < 0:
        raise ValueError("t")
    w = _WirePose(version=PROTOCOL_VERSION, type=BINARY_POSE, seq=pose["seq"], t=t)
    for i, name in enumerate(DEVICE_NAMES):
        d = pose.get(name)
        if d is None:  # sent as zero position and identity orientation (as in C++)
            w.devices[i][DEVICE_FLOATS - 1] = 1.0
            continue
        try:
            _check_position(d["p"])
            _check_unit_quat(d["q"])
        except DecodeError as e:
            raise ValueError(f"{name}: {e.code}") from None
        w.mask |= 1 << i
        w.devices[i] = [*d["p"], *d["q"]]
    s = Writer()
    _serialize_pose(s, w)
    return bytes(s.out)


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
    code = largest << (3 * ROTATION_COMPONENT_BITS)
    shift = 2 * ROTATION_COMPONENT_BITS
    for i in range(4):
        if i == largest:
            continue
        scaled = sign * c[i] * CODE_CENTER / SQRT_HALF
        v = min(ROTATION_CODE_MAX, max(0, math.floor(scaled + 0.5) + ROTATION_CODE_CENTER))
        code |= v << shift
        shift -= ROTATION_COMPONENT_BITS
    return code


def dequantize_rotation(code: int) -> list[float]:
    largest = (code >> (3 * ROTATION_COMPONENT_BITS)) & ((1 << ROTATION_INDEX_BITS) - 1)
    c = [0.0, 0.0, 0.0, 0.0]
    shift = 2 * ROTATION_COMPONENT_BITS
    total = 0.0
    for i in range(4):
        if i == largest:
            continue
        v = (code >> shift) & ((1 << ROTATION_COMPONENT_BITS) - 1)
        shift -= ROTATION_COMPONENT_BITS
        if v > ROTATION_CODE_MAX:
            raise DecodeError("out_of_range")
        c[i] = (v - CODE_CENTER) * SQRT_HALF / CODE_CENTER
        total = total + c[i] * c[i]
    if total > 1.0:
        raise DecodeError("non_unit_quaternion")
    c[largest] = math.sqrt(1.0 - total)
    return c


# ---- Frame: type 2 ----
# Header (16): u8 version | u8 type | u16 avatar count | u32 tick | f64 server time
# Avatar: u16 id | u32 last seq | u8 flags | i16 x3 root mm | 22 x 29-bit rotations, padded to a
#   byte (80) | [u8 x2 step progress if flags bit 4] | [i16 x3 COM mm, i16 x3 COP mm if flags bit 5]
# flags: bits 0-1 left foot state, 2-3 right foot state, 4 step progress, 5 debug, 6-7 zero.

@dataclass
class _WireFrameHeader:
    version: int = 0
    type: int = 0
    count: int = 0
    tick: int = 0
    t: float = 0.0


def _serialize_frame_header(s, h: _WireFrameHeader) -> None:
    h.version = s.u8(h.version)
    h.type = s.u8(h.type)
    h.count = s.u16(h.count)
    h.tick = s.u32(h.tick)
    h.t = s.f64(h.t)


@dataclass
class _WireAvatar:
    id: int = 0
    last_seq: int = 0
    flags: int = 0
    root_mm: list[int] = field(default_factory=lambda: [0, 0, 0])
    rotations: list[int] = field(default_factory=lambda: [0] * JOINT_COUNT)
    progress: list[int] = field(default_factory=lambda: [0, 0])
    debug_mm: list[int] = field(default_factory=lambda: [0] * 6)  # COM x y z, COP x y z


def _serialize_avatar(s, a: _WireAvatar) -> None:
    a.id = s.u16(a.id)
    a.last_seq = s.u32(a.last_seq)
    a.flags = s.u8(a.flags)
    for i in range(3):
        a.root_mm[i] = s.i16(a.root_mm[i])
    for j in range(JOINT_COUNT):
        a.rotations[j] = s.bits(a.rotations[j], ROTATION_BITS)
    s.align()
    if a.flags & FRAME_FLAG_STEP_PROGRESS:
        for i in range(2):
            a.progress[i] = s.u8(a.progress[i])
    if a.flags & FRAME_FLAG_DEBUG:
        for i in range(6):
            a.debug_mm[i] = s.i16(a.debug_mm[i])


def _optional_flags(a: dict[str, Any]) -> int:
    """The flags that say which optional parts of an avatar follow its rotations."""
    return ((FRAME_FLAG_STEP_PROGRESS if "step_progress" in a else 0)
            | (FRAME_FLAG_DEBUG if "com" in a else 0))


def measure_avatar(a: dict[str, Any]) -> int:
    s = Measurer()
    _serialize_avatar(s, _WireAvatar(flags=_optional_flags(a)))
    return s.size


def _mm(x: float) -> int:
    if not math.isfinite(x) or abs(x) > MAX_POSITION_ABS_M:
        raise ValueError("position")
    return math.floor(x * 1000.0 + 0.5)


def _to_wire(a: dict[str, Any]) -> _WireAvatar:
    feet = a["feet"][0] | (a["feet"][1] << FRAME_FOOT_STATE_BITS)
    w = _WireAvatar(id=a["id"], last_seq=a["last_seq"], flags=feet | _optional_flags(a),
                    root_mm=[_mm(c) for c in a["root"]],
                    rotations=[quantize_rotation(q) for q in a["rotations"]])
    if "step_progress" in a:
        w.progress = [math.floor(min(1.0, max(0.0, p)) * STEP_PROGRESS_CODE_MAX + 0.5)
                      for p in a["step_progress"]]
    if "com" in a:
        w.debug_mm = [_mm(c) for c in [*a["com"], *a["cop"]]]
    return w


def _check_mm(values) -> None:
    if any(c > MAX_POSITION_MM or c < -MAX_POSITION_MM for c in values):
        raise DecodeError("out_of_range")


def _from_wire(w: _WireAvatar) -> dict[str, Any]:
    """Same check order as the C++ decoder (from_wire)."""
    left, right = w.flags & FOOT_MASK, (w.flags >> FRAME_FOOT_STATE_BITS) & FOOT_MASK
    if w.id == 0 or w.flags & FRAME_FLAG_RESERVED or left > 2 or right > 2:
        raise DecodeError("out_of_range")
    _check_mm(w.root_mm)
    a: dict[str, Any] = {
        "id": w.id, "last_seq": w.last_seq, "root": [c / 1000.0 for c in w.root_mm],
        "rotations": [dequantize_rotation(code) for code in w.rotations], "feet": [left, right],
    }
    if w.flags & FRAME_FLAG_STEP_PROGRESS:
        a["step_progress"] = [p / float(STEP_PROGRESS_CODE_MAX) for p in w.progress]
    if w.flags & FRAME_FLAG_DEBUG:
        _check_mm(w.debug_mm)
        a["com"] = [c / 1000.0 for c in w.debug_mm[:3]]
        a["cop"] = [c / 1000.0 for c in w.debug_mm[3:]]
    return a


def decode_frame(data: bytes) -> dict[str, Any]:
    if len(data) > MAX_SERVER_MESSAGE_BYTES:
        raise DecodeError("oversized")
    if peek_binary_type(data) != BINARY_FRAME:
        raise DecodeError("unexpected_type")
    if len(data) < FRAME_HEADER_BYTES:
        raise DecodeError("truncated")
    s = Reader(data)
    h = _WireFrameHeader()
    _serialize_frame_header(s, h)
    if not math.isfinite(h.t):
        raise DecodeError("not_finite")
    if h.t < 0 or h.count > MAX_AVATARS_PER_FRAME:
        raise DecodeError("out_of_range")
    # Each avatar needs at least AVATAR_BASE_BYTES: refuse early instead of allocating for a lie.
    if s.remaining < h.count * AVATAR_BASE_BYTES:
        raise DecodeError("truncated")
    avatars = []
    for _ in range(h.count):
        w = _WireAvatar()
        _serialize_avatar(s, w)
        if s.error:
            raise DecodeError(s.error)
        avatars.append(_from_wire(w))
    if s.remaining != 0:
        raise DecodeError("trailing_bytes")
    return {"type": "frame", "tick": h.tick, "t": h.t, "avatars": avatars}


_PEEK_HEADER = struct.Struct("<BBHI")  # version, type, avatar count, tick (then f64 time)
_PEEK_AVATAR = struct.Struct("<HIBhhh")  # id, last seq, flags, root mm x y z (then rotations)


def peek_frame_bodies(data: bytes) -> tuple[int, list[tuple[int, tuple[float, float, float]]]]:
    """A frame's tick and each body's avatar id and root position (m), without decoding the
    rotations: for tools that watch many sockets in one Python process (a full ``decode_frame``
    of a 64-avatar frame costs milliseconds). Checks the framing (version, type, sizes) only;
    ``decode_frame`` validates everything."""
    if len(data) < FRAME_HEADER_BYTES:
        raise DecodeError("truncated")
    version, kind, count, tick = _PEEK_HEADER.unpack_from(data)
    if version != PROTOCOL_VERSION:
        raise DecodeError("bad_version")
    if kind != BINARY_FRAME:
        raise DecodeError("unexpected_type")
    at = FRAME_HEADER_BYTES
    bodies = []
    for _ in range(count):
        if len(data) < at + AVATAR_BASE_BYTES:
            raise DecodeError("truncated")
        avatar_id, _, flags, x, y, z = _PEEK_AVATAR.unpack_from(data, at)
        bodies.append((avatar_id, (x / 1000.0, y / 1000.0, z / 1000.0)))
        at += AVATAR_BASE_BYTES
        at += 2 if flags & FRAME_FLAG_STEP_PROGRESS else 0
        at += 12 if flags & FRAME_FLAG_DEBUG else 0
    if at > len(data):
        raise DecodeError("truncated")
    if at != len(data):
        raise DecodeError("trailing_bytes")
    return tick, bodies


def encode_frame(frame: dict[str, Any]) -> bytes:
    """Encodes a frame dict (tools and tests; the server encodes in C++)."""
    avatars = frame["avatars"]
    if len(avatars) > MAX_AVATARS_PER_FRAME:
        raise ValueError("too many avatars")
    s = Writer()
    _serialize_frame_header(s, _WireFrameHeader(PROTOCOL_VERSION, BINARY_FRAME, len(avatars),
                                                frame["tick"], frame["t"]))
    for a in avatars:
        _serialize_avatar(s, _to_wire(a))
    return bytes(s.out)
