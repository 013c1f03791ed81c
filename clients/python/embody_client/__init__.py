"""Embody wire protocol (docs/protocol.md) for Python: codec and a small asyncio client."""

from .binary import (
    decode_frame, decode_pose_binary, dequantize_rotation, encode_frame, encode_pose_binary,
    measure_avatar, peek_binary_type, peek_frame_bodies, quantize_rotation,
)
from .text import decode_client_text, decode_server_text, encode_text, make_join
from .token import (
    base64url_decode, base64url_encode, is_identifier, make_join_token, parse_join_token,
    signing_input,
)
from .wire import *  # noqa: F401,F403  constants, CloseCode, DecodeError

__all__ = [
    "decode_frame", "decode_pose_binary", "dequantize_rotation", "encode_frame",
    "encode_pose_binary", "measure_avatar", "peek_binary_type", "peek_frame_bodies",
    "quantize_rotation",
    "decode_client_text", "decode_server_text", "encode_text", "make_join", "base64url_decode",
    "base64url_encode", "is_identifier", "make_join_token", "parse_join_token", "signing_input",
    "EmbodyClient", "Backoff", "should_reconnect", "endpoint_url", "DecodeError", "CloseCode",
]


def __getattr__(name):  # the client imports websockets; load it only when asked for
    if name in ("EmbodyClient", "Backoff", "should_reconnect", "endpoint_url"):
        from . import client
        return getattr(client, name)
    raise AttributeError(name)
