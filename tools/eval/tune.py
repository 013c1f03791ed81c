#!/usr/bin/env python3
"""Fit the embody preset's gait and posture values to the bundled mocap with embody-eval.

    python3 tools/eval/tune.py --eval build/ci/tools/eval/embody-eval --iterations 300 \
        --out /tmp/tuned.json

Local random search: start from the current embody preset (plus --start FILE.json, overrides by
SolverParams field name), perturb a few of the searched fields at a time within their bounds, and
keep a candidate when it scores better. The score is the mean lower-body MPJPE (cm) over the clips
at every --tick-hz rate, plus penalties for breaking issue 4's other bars at any rate: embody must
beat seed on lower-body MPJPE and foot skating on at least --min-wins clips, its mean stance width
must be within 25 % of the captured one, its jitter at most 1.5x the captured. Prints progress,
writes the best overrides (a file for `embody-eval --params`) to --out. Deterministic for a seed.

The clips are both the tuning set and the test set (docs/accuracy.md, "Limits"); scoring at three
tick rates keeps values that only work at one of them out.
"""

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile

# Field: (low, high). Every field is a SolverParams float (core/include/embody/core/solver_params.h).
SEARCHED = {
    "leg_slack_ratio": (0.0, 0.06),
    "gait_swing_share": (0.5, 1.0),
    "gait_stance_lead_share": (0.1, 1.5),
    "gait_bob_hysteresis_m": (0.002, 0.015),
    "gait_lock_timeout_periods": (1.0, 3.0),
    "gait_lock_min_speed_mps": (0.1, 1.0),
    "gait_lock_tolerance": (0.05, 0.5),
    "gait_step_duration_s": (0.15, 0.6),
    "gait_trigger_m": (0.1, 0.6),
    "gait_lead_s": (0.0, 0.6),
    "max_step_length_m": (0.35, 0.9),
    "stance_width_m": (0.12, 0.35),
    "turn_in_place_rad": (0.3, 1.2),
    "turn_heading_tau_s": (0.1, 3.0),
    "step_cooldown_s": (0.0, 0.3),
    "hips_yaw_feet_weight": (0.0, 0.5),
    "crouch_pelvis_share": (0.2, 1.0),
    "crouch_dead_zone_m": (0.0, 0.15),
    "hunch_from_hands_gain": (0.0, 2.0),
    "max_stance_width_m": (0.3, 0.7),
    "max_step_height_m": (0.05, 0.25),
    "hmd_speed_filter_tau_s": (0.02, 0.3),
    "gait_bob_trigger_factor": (1.0, 5.0),
    "gait_sway_tau_s": (0.0, 1.0),
    "gait_hand_swing_min_m": (0.02, 0.25),
    "gait_hand_lag_s": (0.0, 0.3),
    "gait_hand_hysteresis_m": (0.01, 0.08),
    "gait_hand_centre_tau_s": (0.3, 3.0),
    "trunk_velocity_feedforward": (0.0, 1.0),
    "leg_ik_softness_m": (0.0, 0.1),
    "gait_unreachable_step_m": (0.0, 0.15),
    "crouch_pelvis_max_drop_share": (0.2, 0.9),
    "crouch_max_lean_share": (0.7, 0.98),
}


def run_eval(eval_bin, clips, params, mode, tick_hz):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as pf:
        json.dump(params, pf)
        params_path = pf.name
    out_path = params_path + ".out.json"
    try:
        cmd = [eval_bin, "--mode", mode, "--tick-hz", str(tick_hz), "--json", out_path]
        if params:
            cmd += ["--params", params_path]
        proc = subprocess.run(cmd + clips, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True, check=False)
        if proc.returncode != 0:
            return None
        with open(out_path) as f:
            return json.load(f)
    finally:
        for p in (params_path, out_path):
            if os.path.exists(p):
                os.unlink(p)


def score(eval_bin, clips, params, seeds, rates, min_wins, win_penalty):
    total = 0.0
    detail = []
    for rate in rates:
        r = run_eval(eval_bin, clips, params, "embody", rate)
        if r is None:
            return float("inf"), "refused"
        seed = seeds[rate]
        wins = 0
        for c, s in zip(r["clips"], seed["clips"]):
            m, sm = c["metrics"], s["metrics"]
            if (m["mpjpe_lower_cm"] < sm["mpjpe_lower_cm"]
                    and m["skate_at_captured_contact_cm_s"]
                    < sm["skate_at_captured_contact_cm_s"]):
                wins += 1
        mean = r["mean"]
        lower = mean["mpjpe_lower_cm"]
        width = mean["stance_width_solved_cm"] / mean["stance_width_captured_cm"]
        jitter = mean["jitter_solved_m_s3"] / mean["jitter_captured_m_s3"]
        penalty = win_penalty * max(0, min_wins - wins)
        penalty += 20.0 * max(0.0, abs(width - 1.0) - 0.22)
        penalty += 10.0 * max(0.0, jitter - 1.4)
        total += lower + penalty
        detail.append(f"{rate:g} Hz lower {lower:.2f} wins {wins} width {width:.2f} "
                      f"jitter {jitter:.2f}")
    return total / len(rates), "; ".join(detail)


def sensitivity(args, clips, start, preset, seeds, rates, start_score):
    """Each searched field moved by -share and +share of its value, one at a time."""
    changes = []
    for name, (lo, hi) in SEARCHED.items():
        value = start.get(name, preset[name])
        if value == 0:
            continue  # a switch that is off: no relative move
        for sign in (-1.0, 1.0):
            cand = dict(start)
            cand[name] = round(value * (1.0 + sign * args.sensitivity), 6)
            s, detail = score(args.eval, clips, cand, seeds, rates, args.min_wins,
                              args.win_penalty)
            if s == float("inf"):
                print(f"{name} {cand[name]:g}: refused by embody-eval", flush=True)
                continue
            changes.append(s - start_score)
            print(f"{name} {cand[name]:g}: score {s:+.3f} ({s - start_score:+.3f})  ({detail})",
                  flush=True)
    if not changes:
        return
    ordered = sorted(abs(c) for c in changes)
    worse = sum(1 for c in changes if c > 0.5)
    print(f"sensitivity {args.sensitivity:g}: {len(changes)} moves, median |change| "
          f"{ordered[len(ordered) // 2]:.3f}, largest {ordered[-1]:.3f}, "
          f"{worse} worse by more than 0.5")


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--eval", required=True, help="path of the embody-eval executable")
    ap.add_argument("--clips", default="data/mocap", help="folder of .bvh clips (data/mocap)")
    ap.add_argument("--start", help="JSON overrides to start from (default: the preset itself)")
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--rates", default="30,60,90", help="tick rates scored, Hz (30,60,90)")
    ap.add_argument("--min-wins", type=int, default=8)
    ap.add_argument("--win-penalty", type=float, default=2.0,
                    help="cm added to the score per clip short of --min-wins (2)")
    ap.add_argument("--freeze", default="",
                    help="comma-separated searched fields to leave at their start value")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", help="where the best overrides are written (needed for a search)")
    ap.add_argument("--sensitivity", type=float, metavar="SHARE",
                    help="instead of searching, move each searched field of the start preset by "
                         "-SHARE and +SHARE of its value (e.g. 0.05) and print how the score, the "
                         "mean lower body and the wins change")
    args = ap.parse_args()
    if args.out is None and args.sensitivity is None:
        sys.exit("tune.py: --out is needed for a search (or give --sensitivity SHARE)")

    clips = sorted(os.path.join(args.clips, f) for f in os.listdir(args.clips)
                   if f.endswith(".bvh"))
    if not clips:
        sys.exit(f"tune.py: no .bvh clips in {args.clips}")
    rates = [float(r) for r in args.rates.split(",")]
    seeds = {rate: run_eval(args.eval, clips, {}, "seed", rate) for rate in rates}
    if any(v is None for v in seeds.values()):
        sys.exit("tune.py: embody-eval failed in seed mode")
    best = {}
    if args.start:
        with open(args.start) as f:
            best = json.load(f)
    # Where a searched field is not overridden, perturb the preset's own value.
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as pf:
        json.dump(best, pf)
    try:
        preset = json.loads(subprocess.run([args.eval, "--params", pf.name, "--print-params"],
                                           capture_output=True, text=True, check=True).stdout)
    finally:
        os.unlink(pf.name)
    best_score, best_detail = score(args.eval, clips, best, seeds, rates, args.min_wins, args.win_penalty)
    print(f"start: {best_score:.3f}  ({best_detail})", flush=True)
    if args.sensitivity is not None:
        sensitivity(args, clips, best, preset, seeds, rates, best_score)
        return
    rng = random.Random(args.seed)
    frozen = {n for n in args.freeze.split(",") if n}
    unknown = frozen - set(SEARCHED)
    if unknown:
        sys.exit(f"tune.py: --freeze names fields that are not searched: {sorted(unknown)}")
    names = [n for n in SEARCHED if n not in frozen]
    for it in range(1, args.iterations + 1):
        cand = dict(best)
        for name in rng.sample(names, rng.choice([1, 1, 2, 3])):
            lo, hi = SEARCHED[name]
            current = cand.get(name, preset[name])
            if rng.random() < 0.15:
                value = rng.uniform(lo, hi)
            else:
                value = current + rng.gauss(0.0, 0.15 * (hi - lo))
            cand[name] = round(min(hi, max(lo, value)), 4)
        s, detail = score(args.eval, clips, cand, seeds, rates, args.min_wins, args.win_penalty)
        if s < best_score:
            best, best_score, best_detail = cand, s, detail
            print(f"[{it}/{args.iterations}] {best_score:.3f}  ({detail})", flush=True)
            with open(args.out, "w") as f:
                json.dump(best, f, indent=2, sort_keys=True)
        elif it % 25 == 0:
            print(f"[{it}/{args.iterations}] best {best_score:.3f}", flush=True)
    with open(args.out, "w") as f:
        json.dump(best, f, indent=2, sort_keys=True)
    print(f"best: {best_score:.3f}  ({best_detail})\nwrote {args.out}")


if __name__ == "__main__":
    main()
