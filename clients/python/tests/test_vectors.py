"""The shared golden vectors of proto/vectors/ (also read by the C++ and TypeScript tests)."""

import hashlib
import hmac
import math

import pytest

from conftest import VECTORS, load_index
from embody_client import (
    DecodeError, PROTOCOL_VERSION, decode_client_text, decode_frame, decode_pose_binary,
    decode_server_text, encode_frame, encode_pose_binary, parse_join_token,
)

INDEX = load_index()
DECODERS = {
    "pose_binary": decode_pose_binary,
    "frame": decode_frame,
    "client_text": decode_client_text,
    "server_text": decode_server_text,
    "token": lambda b: parse_join_token(b.decode("utf-8")),
}


def near(actual, expected, path="$"):
    """None when equal (numbers within 1e-6 relative), else where they differ."""
    if isinstance(expected, bool) or expected is None or isinstance(expected, str):
        return None if actual == expected and type(actual) is type(expected) else f"{path}: {actual!r} != {expected!r}"
    if isinstance(expected, (int, float)):
        if isinstance(actual, bool) or not isinstance(actual, (int, float)):
            return f"{path}: {actual!r} is not a number"
        return None if abs(actual - expected) <= 1e-6 * max(1.0, abs(expected)) else f"{path}: {actual} != {expected}"
    if isinstance(expected, list):
        if not isinstance(actual, list) or len(actual) != len(expected):
            return f"{path}: length"
        for i, (a, e) in enumerate(zip(actual, expected)):
            if (r := near(a, e, f"{path}[{i}]")):
                return r
        return None
    if not isinstance(actual, dict) or sorted(actual) != sorted(expected):
        return f"{path}: keys {sorted(actual) if isinstance(actual, dict) else actual} vs {sorted(expected)}"
    for k in expected:
        if (r := near(actual[k], expected[k], f"{path}.{k}")):
            return r
    return None


def test_index_is_for_this_protocol_version():
    assert INDEX["protocol_version"] == PROTOCOL_VERSION
    assert len(INDEX["vectors"]) > 60


@pytest.mark.parametrize("v", INDEX["vectors"], ids=lambda v: v["name"])
def test_vector(v):
    data = (VECTORS / v["file"]).read_bytes()
    decode = DECODERS[v["decoder"]]
    if "error" in v:
        with pytest.raises(DecodeError) as e:
            decode(data)
        assert e.value.code == v["error"]
        return
    decoded = decode(data)
    assert near(decoded, v["expect"], v["name"]) is None, near(decoded, v["expect"], v["name"])
    if v["canonical"] and v["decoder"] == "pose_binary":
        assert encode_pose_binary(decoded) == data
    if v["canonical"] and v["decoder"] == "frame":
        assert encode_frame(decoded) == data


def test_token_valid_carries_the_hmac_of_its_signing_input():
    v = next(x for x in INDEX["vectors"] if x["name"] == "token_valid")
    token = parse_join_token((VECTORS / v["file"]).read_text())
    mac = hmac.new(v["hmac_key"].encode(), token["signing_input"].encode(), hashlib.sha256)
    assert mac.hexdigest() == v["hmac_sha256_hex"]


def test_binary_pose_and_its_json_form_decode_to_the_same_value():
    a = decode_pose_binary((VECTORS / "pose_binary_all_devices.bin").read_bytes())
    b = decode_client_text((VECTORS / "pose_json_all_devices.txt").read_bytes())
    assert near(a, b) is None


@pytest.mark.parametrize("v", [v for v in INDEX["vectors"]
                               if v["decoder"] == "frame" and "error" not in v],
                         ids=lambda v: v["name"])
def test_peek_frame_bodies_agrees_with_decode_frame_on_every_valid_frame(v):
    from embody_client import peek_frame_bodies
    data = (VECTORS / v["file"]).read_bytes()
    frame = decode_frame(data)
    tick, bodies = peek_frame_bodies(data)
    assert tick == frame["tick"]
    assert [i for i, _ in bodies] == [a["id"] for a in frame["avatars"]]
    for (_, root), a in zip(bodies, frame["avatars"]):
        assert near(list(root), a["root"]) is None


def test_peek_frame_bodies_refuses_a_truncated_or_padded_frame():
    from embody_client import peek_frame_bodies
    data = (VECTORS / "frame_two_avatars.bin").read_bytes()
    for bad, code in ((data[:-1], "truncated"), (data + b"\0", "trailing_bytes"),
                      (data[:10], "truncated")):
        with pytest.raises(DecodeError) as e:
            peek_frame_bodies(bad)
        assert e.value.code == code
