"""JSON control messages, with the same rules as proto/src/text.cpp.

Decoders validate and return canonical dicts (known fields only, in the wire's key order, absent
optionals omitted), so ``json.dumps(decoded)`` is a valid message again. They raise
``DecodeError`` with the stable name shared with C++ and TypeScript, and nothing else.
"""

from __future__ import annotations

import json
import math
from typing import Any

from .token import is_identifier
from .wire import (
    CLIENT_TEXT_TYPES, DEVICE_NAMES, ERROR_CODES, JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS, MAX_AVATARS_PER_FRAME,
    MAX_AVATAR_BYTES, MAX_CLIENT_MESSAGE_BYTES, MAX_ERROR_MESSAGE_BYTES, MAX_HEIGHT_M, MAX_MASS_KG, MAX_NAME_BYTES,
    MAX_POSITION_ABS_M, MAX_REST_OFFSET_ABS_M, MAX_SERVER_MESSAGE_BYTES, MAX_TICK_RATE_HZ,
    MAX_TOKEN_BYTES, MIN_HEIGHT_M, MIN_MASS_KG, MIN_TICK_RATE_HZ, PROTOCOL_VERSION,
    SERVER_TEXT_TYPES, SEXES, UNIT_QUATERNION_TOLERANCE, DecodeError,
)

CLIENT_TYPES = CLIENT_TEXT_TYPES
SERVER_TYPES = SERVER_TEXT_TYPES


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _field(o: dict, key: str):
    if key not in o:
        raise DecodeError("missing_field")
    return o[key]


def _num(o: dict, key: str) -> float:
    v = _field(o, key)
    if not _is_number(v):
        raise DecodeError("wrong_field_type")
    return v


def _uint(o: dict, key: str, maximum: int) -> int:
    v = _field(o, key)
    if isinstance(v, bool) or not isinstance(v, int):
        raise DecodeError("wrong_field_type")  # 1.5 and 1.0 alike: integers carry no fraction
    if v < 0 or v > maximum:
        raise DecodeError("out_of_range")
    return v


def _str(o: dict, key: str) -> str:
    v = _field(o, key)
    if not isinstance(v, str):
        raise DecodeError("wrong_field_type")
    return v


def _absent(o: dict, key: str) -> bool:
    return o.get(key) is None


def _opt_number(o: dict, key: str, lo: float, hi: float) -> float | None:
    if _absent(o, key):
        return None
    v = _num(o, key)
    if v < lo or v > hi:
        raise DecodeError("out_of_range")
    return v


def _numbers(o: dict, key: str, n: int) -> list:
    v = _field(o, key)
    if not isinstance(v, list):
        raise DecodeError("wrong_field_type")
    if len(v) != n:
        raise DecodeError("out_of_range")
    if not all(_is_number(e) for e in v):
        raise DecodeError("wrong_field_type")
    return list(v)


def _vec3(o: dict, key: str, limit: float) -> list:
    a = _numbers(o, key, 3)
    if any(abs(c) > limit for c in a):
        raise DecodeError("out_of_range")
    return a


def _sex(s: str) -> str:
    if s not in SEXES:
        raise DecodeError("out_of_range")
    return s


def _valid_name(s: str) -> bool:
    return 0 < len(s.encode("utf-8")) <= MAX_NAME_BYTES


def _opt_avatar(o: dict) -> str | None:
    """The optional avatar (a URL or a model's name, display only): 1-MAX_AVATAR_BYTES UTF-8
    bytes without control characters; absent or null is None."""
    if _absent(o, "avatar"):
        return None
    a = _str(o, "avatar")
    if not 0 < len(a.encode("utf-8")) <= MAX_AVATAR_BYTES or any(
            ord(c) < 0x20 or ord(c) == 0x7F for c in a):
        raise DecodeError("out_of_range")
    return a


def _profile(o: dict) -> dict:
    if "profile" not in o:
        raise DecodeError("missing_field")
    p = o["profile"]
    if not isinstance(p, dict):
        raise DecodeError("wrong_field_type")
    out = {"sex": _sex(_str(p, "sex")), "mass_kg": _num(p, "mass_kg")}
    if out["mass_kg"] < MIN_MASS_KG or out["mass_kg"] > MAX_MASS_KG:
        raise DecodeError("out_of_range")
    h = _opt_number(p, "height_m", MIN_HEIGHT_M, MAX_HEIGHT_M)
    if h is not None:
        out["height_m"] = h
    return out


def _join(o: dict) -> dict:
    version = _uint(o, "version", 0xFFFFFFFF)
    if version != PROTOCOL_VERSION:
        raise DecodeError("bad_version")
    room = _str(o, "room")
    if not is_identifier(room):
        raise DecodeError("out_of_range")
    name = _str(o, "name")
    if not _valid_name(name):
        raise DecodeError("out_of_range")
    m = {"type": "join", "version": version, "room": room, "name": name}
    if not _absent(o, "token"):
        token = _str(o, "token")
        if len(token.encode("utf-8")) > MAX_TOKEN_BYTES:
            raise DecodeError("out_of_range")
        m["token"] = token
    avatar = _opt_avatar(o)
    m["profile"] = _profile(o)
    if avatar is not None:
        m["avatar"] = avatar
    return m


# The calibrate's proportions (fractions of the avatar's stature, docs/protocol.md §3), in
# canonical order.
PROPORTION_FIELDS = (
    "eye_height", "chin_height", "neck_height", "shoulder_height", "hip_height", "knee_height",
    "ankle_height", "shoulder_width", "hip_width", "upper_arm_length", "forearm_length",
    "hand_length", "foot_length", "eye_forward", "upper_trunk_share", "middle_trunk_share",
)


def valid_proportions(p: dict) -> bool:
    """The protocol's rule: every field in [0, 1], positive lengths, heights in order."""
    if any(not math.isfinite(p[k]) or p[k] < 0 or p[k] > 1 for k in PROPORTION_FIELDS):
        return False
    positive = all(p[k] > 0 for k in ("ankle_height", "shoulder_width", "hip_width",
                                       "upper_arm_length", "forearm_length", "hand_length",
                                       "foot_length"))
    ordered = (p["ankle_height"] < p["knee_height"] < p["hip_height"] < p["shoulder_height"]
               <= p["neck_height"] < p["chin_height"] < p["eye_height"])
    return positive and ordered and p["upper_trunk_share"] + p["middle_trunk_share"] < 1


def _calibrate(o: dict) -> dict:
    m: dict[str, Any] = {"type": "calibrate"}
    if not _absent(o, "sex"):
        m["sex"] = _sex(_str(o, "sex"))
    for key, lo, hi in (("mass_kg", MIN_MASS_KG, MAX_MASS_KG), ("height_m", MIN_HEIGHT_M, MAX_HEIGHT_M)):
        v = _opt_number(o, key, lo, hi)
        if v is not None:
            m[key] = v
    if not _absent(o, "proportions"):
        p = o["proportions"]
        if not isinstance(p, dict):
            raise DecodeError("wrong_field_type")
        out = {}
        for key in PROPORTION_FIELDS:
            v = _num(p, key)
            if v < 0 or v > 1:
                raise DecodeError("out_of_range")
            out[key] = v
        if not valid_proportions(out):
            raise DecodeError("out_of_range")
        m["proportions"] = out
    return m


def _pose(o: dict) -> dict:
    seq = _uint(o, "seq", 0xFFFFFFFF)
    t = _num(o, "t")
    if t < 0:
        raise DecodeError("out_of_range")
    m: dict[str, Any] = {"type": "pose", "seq": seq, "t": t}
    for name in DEVICE_NAMES:
        if _absent(o, name):
            continue
        d = o[name]
        if not isinstance(d, dict):
            raise DecodeError("wrong_field_type")
        p = _vec3(d, "p", MAX_POSITION_ABS_M)
        q = _numbers(d, "q", 4)
        norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
            raise DecodeError("non_unit_quaternion")
        m[name] = {"p": p, "q": q}
    return m


def _avatar(a: Any) -> dict:
    if not isinstance(a, dict):
        raise DecodeError("wrong_field_type")
    avatar_id = _uint(a, "id", 0xFFFF)
    if avatar_id == 0:
        raise DecodeError("out_of_range")
    name = _str(a, "name")
    if not _valid_name(name):
        raise DecodeError("out_of_range")
    profile = _profile(a)
    if "skeleton" not in a:
        raise DecodeError("missing_field")
    sk = a["skeleton"]
    if not isinstance(sk, list):
        raise DecodeError("wrong_field_type")
    if len(sk) != JOINT_COUNT:
        raise DecodeError("out_of_range")
    bones = []
    for i, bone in enumerate(sk):
        if not isinstance(bone, dict):
            raise DecodeError("wrong_field_type")
        bone_name = _str(bone, "name")
        if bone_name != JOINT_NAMES[i]:
            raise DecodeError("out_of_range")
        if "parent" not in bone:
            raise DecodeError("missing_field")
        parent = bone["parent"]
        if isinstance(parent, bool) or not isinstance(parent, int):
            raise DecodeError("wrong_field_type")
        if parent != JOINT_PARENTS[i]:
            raise DecodeError("out_of_range")
        bones.append({"name": bone_name, "parent": parent,
                      "offset": _vec3(bone, "offset", MAX_REST_OFFSET_ABS_M)})
    info = {"id": avatar_id, "name": name, "profile": profile, "skeleton": bones}
    if "eyes" in a:  # the headset's point relative to the head joint, head frame, m (optional)
        info["eyes"] = _vec3(a, "eyes", MAX_REST_OFFSET_ABS_M)
    avatar = _opt_avatar(a)
    if avatar is not None:  # the model its join named, relayed (display only)
        info["avatar"] = avatar
    return info


def _avatar_field(o: dict) -> dict:
    if "avatar" not in o:
        raise DecodeError("missing_field")
    return _avatar(o["avatar"])


def _welcome(o: dict) -> dict:
    version = _uint(o, "version", 0xFFFFFFFF)
    if version != PROTOCOL_VERSION:
        raise DecodeError("bad_version")
    avatar_id = _uint(o, "avatar_id", 0xFFFF)
    if avatar_id == 0:
        raise DecodeError("out_of_range")
    room = _str(o, "room")
    if not is_identifier(room):
        raise DecodeError("out_of_range")
    tick = _uint(o, "tick_rate_hz", 0xFFFFFFFF)
    if tick < MIN_TICK_RATE_HZ or tick > MAX_TICK_RATE_HZ:
        raise DecodeError("out_of_range")
    t = _num(o, "t")
    if t < 0:
        raise DecodeError("out_of_range")
    if "avatars" not in o:
        raise DecodeError("missing_field")
    avatars = o["avatars"]
    if not isinstance(avatars, list):
        raise DecodeError("wrong_field_type")
    if len(avatars) > MAX_AVATARS_PER_FRAME:
        raise DecodeError("out_of_range")
    return {"type": "welcome", "version": version, "avatar_id": avatar_id, "room": room,
            "tick_rate_hz": tick, "t": t, "avatars": [_avatar(a) for a in avatars]}


def _server_body(kind: str, o: dict) -> dict:
    if kind == "welcome":
        return _welcome(o)
    if kind in ("avatar_joined", "avatar_updated"):
        return {"type": kind, "avatar": _avatar_field(o)}
    if kind == "avatar_left":
        avatar_id = _uint(o, "id", 0xFFFF)
        if avatar_id == 0:
            raise DecodeError("out_of_range")
        return {"type": "avatar_left", "id": avatar_id}
    if kind == "error":
        code = _str(o, "code")
        if code not in ERROR_CODES:
            raise DecodeError("out_of_range")
        message = _str(o, "message")
        if len(message.encode("utf-8")) > MAX_ERROR_MESSAGE_BYTES:
            raise DecodeError("out_of_range")
        return {"type": "error", "code": code, "message": message}
    return {"type": "pong", "t": _num(o, "t"), "server_t": _num(o, "server_t")}


def _client_body(kind: str, o: dict) -> dict:
    if kind == "join":
        return _join(o)
    if kind == "calibrate":
        return _calibrate(o)
    if kind == "leave":
        return {"type": "leave"}
    if kind == "pose":
        return _pose(o)
    return {"type": "ping", "t": _num(o, "t")}


def _reject_constant(name: str):
    raise ValueError(name)  # NaN, Infinity, -Infinity are not JSON


def _parse_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(text)  # 1e999: a parse error for nlohmann-json too
    return v


def _decode(data: str | bytes, limit: int, mine, theirs, body) -> dict:
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    if len(raw) > limit:
        raise DecodeError("oversized")
    try:
        doc = json.loads(raw.decode("utf-8"), parse_constant=_reject_constant,
                         parse_float=_parse_float)
    except (ValueError, RecursionError):
        raise DecodeError("bad_json") from None
    if not isinstance(doc, dict):
        raise DecodeError("bad_json")
    kind = _str(doc, "type")
    if kind in theirs:
        raise DecodeError("unexpected_type")
    if kind not in mine:
        raise DecodeError("unknown_type")
    return body(kind, doc)


def decode_client_text(data: str | bytes) -> dict:
    """Client -> server messages: join, calibrate, leave, pose, ping."""
    return _decode(data, MAX_CLIENT_MESSAGE_BYTES, CLIENT_TYPES, SERVER_TYPES, _client_body)


def decode_server_text(data: str | bytes) -> dict:
    """Server -> client messages: welcome, avatar_joined/updated/left, error, pong."""
    return _decode(data, MAX_SERVER_MESSAGE_BYTES, SERVER_TYPES, CLIENT_TYPES, _server_body)


def encode_text(message: dict) -> str:
    """Compact JSON of a message dict in the canonical shapes above."""
    return json.dumps(message, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


def make_join(room: str, name: str, sex: str, mass_kg: float, height_m: float | None = None,
              token: str | None = None, avatar: str | None = None) -> dict:
    m: dict[str, Any] = {"type": "join", "version": PROTOCOL_VERSION, "room": room, "name": name}
    if token is not None:
        m["token"] = token
    profile: dict[str, Any] = {"sex": sex, "mass_kg": mass_kg}
    if height_m is not None:
        profile["height_m"] = height_m
    m["profile"] = profile
    if avatar is not None:
        m["avatar"] = avatar
    return m
