"""Wire constants, limits, close codes and error names of the Embody protocol, version 1.

Mirrors proto/include/embody/proto/wire.h; docs/protocol.md is the specification.
"""

from __future__ import annotations

import enum

PROTOCOL_VERSION = 1
ENDPOINT_PATH = "/v1/avatar"
SUBPROTOCOL = "embody.v1"

JOINT_COUNT = 22
JOINT_NAMES = (
    "hips", "spine", "chest", "upperChest", "neck", "head",
    "leftShoulder", "leftUpperArm", "leftLowerArm", "leftHand",
    "rightShoulder", "rightUpperArm", "rightLowerArm", "rightHand",
    "leftUpperLeg", "leftLowerLeg", "leftFoot", "leftToes",
    "rightUpperLeg", "rightLowerLeg", "rightFoot", "rightToes",
)
JOINT_PARENTS = (-1, 0, 1, 2, 3, 4, 3, 6, 7, 8, 3, 10, 11, 12, 0, 14, 15, 16, 0, 18, 19, 20)
DEVICE_NAMES = ("hmd", "left", "right")

MAX_CLIENT_MESSAGE_BYTES = 4096
MAX_SERVER_MESSAGE_BYTES = 256 * 1024
MAX_AVATARS_PER_FRAME = 64
MAX_NAME_BYTES = 64
MAX_IDENTIFIER_BYTES = 64
MAX_TOKEN_BYTES = 512
MAX_ERROR_MESSAGE_BYTES = 256
MAX_POSE_RATE_HZ = 120.0
MIN_TICK_RATE_HZ, MAX_TICK_RATE_HZ = 30, 120
MAX_POSITION_ABS_M = 32.0
UNIT_QUATERNION_TOLERANCE = 1e-3
MAX_REST_OFFSET_ABS_M = 2.0
MIN_MASS_KG, MAX_MASS_KG = 20.0, 300.0
MIN_HEIGHT_M, MAX_HEIGHT_M = 1.0, 2.5

BINARY_POSE = 1
BINARY_FRAME = 2
POSE_BINARY_BYTES = 100
FRAME_HEADER_BYTES = 16
AVATAR_BASE_BYTES = 93
ROTATION_COMPONENT_BITS = 9
ROTATION_BITS = 2 + 3 * ROTATION_COMPONENT_BITS

ERROR_CODES = (
    "bad_message", "not_joined", "already_joined", "bad_pose", "rate_limited", "room_full",
    "bad_token", "bad_version", "internal",
)


class DecodeError(Exception):
    """A message was refused. ``code`` is the stable name shared with C++ and TypeScript."""

    CODES = (
        "truncated", "oversized", "trailing_bytes", "bad_version", "unknown_type",
        "unexpected_type", "not_finite", "non_unit_quaternion", "out_of_range", "bad_json",
        "missing_field", "wrong_field_type", "bad_token",
    )

    def __init__(self, code: str):
        assert code in self.CODES, code
        super().__init__(code)
        self.code = code


class CloseCode(enum.IntEnum):
    """4000-4099 client error, 4100-4199 overload, 4200-4299 server error, 4900-4999 normal."""

    NORMAL = 1000
    GOING_AWAY = 1001
    POLICY_VIOLATION = 1008
    MESSAGE_TOO_BIG = 1009
    INTERNAL_ERROR = 1011
    PROTOCOL_ERROR = 4000
    BAD_TOKEN = 4001
    BAD_ORIGIN = 4002
    TOKEN_EXPIRED = 4003
    UNSUPPORTED_VERSION = 4004
    NOT_JOINED = 4005
    ALREADY_JOINED = 4006
    INVALID_INPUT = 4007
    RATE_LIMITED = 4100
    SLOW_CONSUMER = 4101
    ROOM_FULL = 4102
    SERVER_FULL = 4103
    SERVER_ERROR = 4200
    LEFT = 4900
    REPLACED = 4901
    IDLE_TIMEOUT = 4902
