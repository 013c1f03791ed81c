#!/usr/bin/env python3
"""Writes the .hidrec recordings the hid-bridge tests play (provenance of every file here).

Run from anywhere: python3 make_recordings.py  (writes next to this script). The poses are the
constants at the top; the tests state the same numbers as expected values.

diy_standing.hidrec  embody-diy-3point reports at 100 Hz for 2 s (loopable), one constant pose:
                     a user standing, looking 30 degrees to the left of -Z, hands low and forward.
diy_loss.hidrec      the same pose: reports 0-1 s, the left point untracked (flag bit clear)
                     0.40-0.50 s, unplug at 1.0 s, plug at 2.0 s, reports 2.0-3.0 s, then silence
                     until the end at 4.0 s.
hydra_hands.hidrec   razer-hydra reports at 100 Hz for 1 s, both controllers at known raw values.
"""
import math
import pathlib
import struct

HERE = pathlib.Path(__file__).resolve().parent

# Poses in the protocol's axes: position (m), quaternion (x, y, z, w).
def yaw(deg):
    h = math.radians(deg) / 2
    return (0.0, math.sin(h), 0.0, math.cos(h))

HMD = ((0.10, 1.638, -0.20), yaw(30.0))
LEFT = ((-0.25, 1.05, -0.35), yaw(10.0))
RIGHT = ((0.30, 1.10, -0.30), yaw(-10.0))


def q15(v):
    return max(-32767, min(32767, round(v * 32767)))


def diy_report(seq, flags, points):
    out = struct.pack("<BBBB", 1, 1, seq & 0xFF, flags)
    for (p, q) in points:
        out += struct.pack("<fff", *p) + struct.pack("<hhhh", *(q15(c) for c in q))
    assert len(out) == 64
    return out


def line(t, data):
    return "%.6f %s\n" % (t, " ".join("%02x" % b for b in data))


def write(name, header, body):
    (HERE / name).write_text("embody-hidrec 1\n# " + header + "\n" + "".join(body))


def standing():
    body = [line(i / 100.0, diy_report(i, 0b111, [HMD, LEFT, RIGHT])) for i in range(200)]
    body.append("2.000000 end\n")
    write("diy_standing.hidrec", "make_recordings.py: embody-diy-3point, constant standing pose", body)


def loss():
    body = []
    for i in range(100):
        t = i / 100.0
        flags = 0b101 if 0.40 <= t < 0.50 else 0b111
        body.append(line(t, diy_report(i, flags, [HMD, LEFT, RIGHT])))
    body.append("1.000000 unplug\n")
    body.append("2.000000 plug\n")
    for i in range(200, 300):
        body.append(line(i / 100.0, diy_report(i, 0b111, [HMD, LEFT, RIGHT])))
    body.append("4.000000 end\n")
    write("diy_loss.hidrec", "make_recordings.py: embody-diy-3point, tracking loss, unplug, silence", body)


# Razer Hydra raw values (device axes x right, y toward the user, z down; mm; quaternion w,x,y,z).
HYDRA_LEFT = ((-200, 150, 300), (1.0, 0.0, 0.0, 0.0))
HYDRA_RIGHT = ((250, 100, 250), (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)))


def hydra_controller(pos, wxyz):
    return struct.pack("<hhh", *pos) + struct.pack(
        "<hhhh", *(max(-32768, min(32767, round(c * 32768))) for c in wxyz)) + bytes(8)


def hydra():
    body = []
    for i in range(100):
        report = bytes(7) + bytes([i & 0xFF]) + hydra_controller(*HYDRA_LEFT) + hydra_controller(*HYDRA_RIGHT)
        report += bytes(52 - len(report))
        assert len(report) == 52
        body.append(line(i / 100.0, report))
    write("hydra_hands.hidrec", "make_recordings.py: razer-hydra, both controllers still", body)


if __name__ == "__main__":
    standing()
    loss()
    hydra()
