#!/usr/bin/env python3
"""The floor-free step count and cadence of tools/eval/match_loso.py: an ankle that moves counts as
a step only when it moves long and far enough, and the cadence error compares step rates clip by
clip, in steps per minute.

    python3 tests/tools/match_loso_test.py
"""
import csv
import os
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools", "eval"))
import match_loso  # noqa: E402

ANKLES = [f"{who}_{side}Ankle_{axis}" for who in ("cap", "sol") for side in ("left", "right")
          for axis in ("x", "z")]


def write_dump(path, clips):
    """clips: name -> list of ticks, each a dict of ANKLES values (missing ones 0)."""
    with open(path, "w", newline="") as f:
        out = csv.DictWriter(f, fieldnames=["clip", "tick"] + ANKLES)
        out.writeheader()
        for name, ticks in clips.items():
            for i, tick in enumerate(ticks):
                out.writerow({"clip": name, "tick": i, **{k: tick.get(k, 0.0) for k in ANKLES}})


def walk(ticks, moves):
    """`ticks` ticks at 60 Hz in which the captured left ankle moves along x at 1 m/s during each
    (start, length) of `moves`, and the solved left ankle moves in every other one."""
    x_cap = x_sol = 0.0
    rows = []
    for t in range(ticks):
        for n, (start, length) in enumerate(moves):
            if start <= t < start + length:
                x_cap += 1.0 / 60.0
                if n % 2 == 0:
                    x_sol += 1.0 / 60.0
        rows.append({"cap_leftAnkle_x": x_cap, "sol_leftAnkle_x": x_sol})
    return rows


def check_moving_steps():
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "dump.csv")
        # Three 20-tick moves (33 cm each): three captured steps, two solved. A 3-tick twitch and a
        # slow 4 cm shuffle are not steps.
        clips = {"three": walk(240, [(10, 20), (80, 20), (150, 20)]),
                 "twitch": walk(120, [(10, 3)]),
                 "shuffle": [{"cap_rightAnkle_z": 0.004 * t} for t in range(10)]}
        write_dump(path, clips)
        steps = match_loso.moving_steps(path)
    assert steps["three"] == {"cap": 3, "sol": 2}, steps["three"]
    assert steps["twitch"] == {"cap": 0, "sol": 0}, steps["twitch"]
    assert steps["shuffle"] == {"cap": 0, "sol": 0}, steps["shuffle"]


def check_motion_cadence_error():
    def clip(solved, captured, ticks):
        return {"metrics": {"moving_steps_solved": solved, "moving_steps_captured": captured,
                            "ticks": ticks}}
    # 6 steps in 240 ticks (4 s) is 90 steps/min; one step too many is 15 steps/min off.
    assert abs(match_loso.motion_cadence_error([clip(7, 6, 240)]) - 15 / 90) < 1e-12
    # Clips weigh by their step rates: a short clip's one-step miss counts more than a long one's.
    share = match_loso.motion_cadence_error([clip(7, 6, 240), clip(11, 12, 480)])
    assert abs(share - (15 + 7.5) / (90 + 90)) < 1e-12, share
    assert match_loso.motion_cadence_error([clip(3, 0, 240)]) is None
    assert match_loso.motion_cadence_error([]) is None


if __name__ == "__main__":
    check_moving_steps()
    check_motion_cadence_error()
    print("match_loso: ok")
