"""Join tokens (structure, plus signing for tests and scripts; the server verifies with OpenSSL).

token = room "." user "." expiry "." base64url(HMAC-SHA256(secret,
        "embody-join-v1|" room "|" user "|" expiry)), unpadded.
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import re
from typing import Any

from .wire import MAX_TOKEN_BYTES, DecodeError

TOKEN_SIGNING_PREFIX = "embody-join-v1|"
_IDENTIFIER = re.compile(r"[A-Za-z0-9_-]{1,64}")
_EXPIRY = re.compile(r"0|[1-9][0-9]{0,11}")
_B64 = re.compile(r"[A-Za-z0-9_-]*")


def is_identifier(text: str) -> bool:
    return _IDENTIFIER.fullmatch(text) is not None


def base64url_encode(data: bytes) -> str:
    return base64.urlsafe_b64encode(data).rstrip(b"=").decode("ascii")


def base64url_decode(text: str) -> bytes | None:
    """None on foreign characters, padding, impossible lengths or non-zero tail bits."""
    if len(text) % 4 == 1 or _B64.fullmatch(text) is None:
        return None
    data = base64.urlsafe_b64decode(text + "=" * (-len(text) % 4))
    return data if base64url_encode(data) == text else None


def signing_input(room: str, user: str, expiry: int) -> str:
    return f"{TOKEN_SIGNING_PREFIX}{room}|{user}|{expiry}"


def parse_join_token(text: str) -> dict[str, Any]:
    if len(text.encode("utf-8")) > MAX_TOKEN_BYTES:
        raise DecodeError("oversized")
    parts = text.split(".")
    if len(parts) != 4:
        raise DecodeError("bad_token")
    room, user, expiry, signature = parts
    if not is_identifier(room) or not is_identifier(user) or _EXPIRY.fullmatch(expiry) is None:
        raise DecodeError("bad_token")
    mac = base64url_decode(signature) if len(signature) == 43 else None
    if mac is None or len(mac) != 32:
        raise DecodeError("bad_token")
    e = int(expiry)
    return {"room": room, "user": user, "expiry": e, "signature": signature,
            "signing_input": signing_input(room, user, e)}


def make_join_token(secret: bytes, room: str, user: str, expiry: int) -> str:
    """Signs a token the way embody-server verifies it (for tests and scripts)."""
    mac = hmac.new(secret, signing_input(room, user, expiry).encode("ascii"), hashlib.sha256)
    return f"{room}.{user}.{expiry}.{base64url_encode(mac.digest())}"
