"""Behaviour of the Python codec beyond the shared vectors."""

import math
import random

import pytest

from embody_client import (
    AVATAR_BASE_BYTES, DecodeError, base64url_decode, base64url_encode, decode_client_text,
    decode_frame, decode_pose_binary, decode_server_text, dequantize_rotation, encode_frame,
    encode_pose_binary, encode_text, make_join, make_join_token, measure_avatar, parse_join_token,
    quantize_rotation,
)


def angle_deg(a, b):
    dot = abs(sum(x * y for x, y in zip(a, b)))
    return math.degrees(2 * math.acos(min(1.0, dot)))


def random_quat(rng):
    c = [rng.gauss(0, 1) for _ in range(4)]
    n = math.sqrt(sum(x * x for x in c))
    return [x / n for x in c]


def test_pose_round_trips_float32_values():
    pose = {"type": "pose", "seq": 3, "t": 0.5, "hmd": {"p": [0.0, 1.5, 0.0], "q": [0.0, 0.0, 0.0, 1.0]}}
    data = encode_pose_binary(pose)
    assert len(data) == 100
    assert decode_pose_binary(data) == pose


def test_pose_encoder_refuses_non_unit_quaternions():
    with pytest.raises(ValueError):
        encode_pose_binary({"type": "pose", "seq": 1, "t": 0, "hmd": {"p": [0, 1, 0], "q": [0, 0, 0, 2]}})


def test_frame_is_93_bytes_per_avatar_and_round_trips_within_bounds():
    rng = random.Random(7)
    avatar = {"id": 5, "last_seq": 11, "root": [1.234, 0.95, -2.5],
              "rotations": [random_quat(rng) for _ in range(22)], "feet": [0, 2]}
    data = encode_frame({"type": "frame", "tick": 9, "t": 1.0, "avatars": [avatar]})
    assert len(data) == 16 + AVATAR_BASE_BYTES
    back = decode_frame(data)["avatars"][0]
    assert back["feet"] == [0, 2]
    assert all(abs(a - b) <= 0.0005 for a, b in zip(back["root"], avatar["root"]))
    assert all(angle_deg(q, r) < 0.56 for q, r in zip(back["rotations"], avatar["rotations"]))


def test_rotation_quantisation_stays_within_the_documented_bound():
    rng = random.Random(1)
    worst = max(angle_deg(q, dequantize_rotation(quantize_rotation(q)))
                for q in (random_quat(rng) for _ in range(20000)))
    assert worst < 0.56


def test_each_avatar_measures_as_the_bytes_it_encodes_to_and_decodes_its_optional_parts():
    base = {"id": 2, "last_seq": 4, "root": [0, 1, 0], "rotations": [[0, 0, 0, 1]] * 22,
            "feet": [2, 1]}
    variants = [base, {**base, "step_progress": [0.5, 1.0]},
                {**base, "com": [0.1, 0.9, 0], "cop": [0, 0, 0.2]},
                {**base, "step_progress": [0.0, 0.25], "com": [0.1, 0.9, 0], "cop": [0, 0, 0.2]}]
    data = encode_frame({"type": "frame", "tick": 7, "t": 2.0, "avatars": variants})
    assert [measure_avatar(a) for a in variants] == [AVATAR_BASE_BYTES + n for n in (0, 2, 12, 14)]
    assert len(data) == 16 + sum(measure_avatar(a) for a in variants)
    back = decode_frame(data)["avatars"]
    assert [a["feet"] for a in back] == [[2, 1]] * 4
    assert [a.get("step_progress") for a in back] == [None, [128 / 255, 1.0], None, [0.0, 64 / 255]]
    assert [a.get("com") for a in back] == [None, None, [0.1, 0.9, 0.0], [0.1, 0.9, 0.0]]


def test_every_truncation_of_a_frame_is_refused():
    avatar = {"id": 1, "last_seq": 0, "root": [0, 1, 0], "rotations": [[0, 0, 0, 1]] * 22,
              "feet": [0, 0], "com": [0, 1, 0], "cop": [0, 0, 0]}
    data = encode_frame({"type": "frame", "tick": 1, "t": 0.0, "avatars": [avatar]})
    for n in range(len(data)):
        with pytest.raises(DecodeError):
            decode_frame(data[:n])


def test_join_from_make_join_decodes_to_itself():
    j = make_join("lobby", "Zoë", "female", 60.0, 1.65)
    assert decode_client_text(encode_text(j)) == j


@pytest.mark.parametrize("text", ["", "{", "null", "[]", '{"type":null}', "NaN",
                                  '{"type":"ping","t":NaN}', '{"type":"pose","seq":1,"t":1,"hmd":[]}'])
def test_garbage_raises_only_decode_error(text):
    for decode in (decode_client_text, decode_server_text):
        with pytest.raises(DecodeError):
            decode(text)


def test_integers_written_with_a_fraction_are_refused():
    with pytest.raises(DecodeError) as e:
        decode_client_text('{"type":"pose","seq":1.0,"t":0}')
    assert e.value.code == "wrong_field_type"


def test_tokens_signed_here_parse():
    token = make_join_token(b"embody-test-secret", "lobby", "user-42", 1893456000)
    assert token == "lobby.user-42.1893456000.R1nrDNIf81wKaFFcG6sGslCqzbkOYAhTUBMgr3CM1mw"
    assert parse_join_token(token)["user"] == "user-42"


def test_base64url_round_trips_every_length():
    for n in range(40):
        data = bytes((i * 37 + 250) & 255 for i in range(n))
        assert base64url_decode(base64url_encode(data)) == data
    assert base64url_decode("AA==") is None
