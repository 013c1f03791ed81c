#!/usr/bin/env python3
"""Fit the embody preset's gait and posture values with embody-eval, and say how well the fit holds
on subjects it never saw.

    python3 tools/eval/tune.py --eval build/ci/tools/eval/embody-eval --iterations 300 \
        --out /tmp/tuned.json
    python3 tools/eval/tune.py --eval build/ci/tools/eval/embody-eval --loso --out /tmp/folds.json

Local random search: start from the current embody preset (plus --start FILE.json, overrides by
SolverParams field name), perturb a few of the searched fields at a time within their bounds, and
keep a candidate when it scores better on the search clips. The score is the mean lower-body MPJPE
(cm) over the clips at every --rates rate, plus penalties: embody must beat seed on lower-body MPJPE
and skating at captured contact on at least --min-wins clips, its mean stance width must be within
22 % of the captured one, its jitter at most 1.4x the captured. Deterministic for a seed.

Every in-sample score is printed with a held-out one beside it ("train X | held-out Y"):
- Plain search (--clips DIR, default data/mocap): the held-out clips are --heldout DIR, or by
  default every clip of data/mocap/manifest.csv whose subject has no clip among the search clips
  (for data/mocap: subject 005). The held-out score has no win penalty (--min-wins is a count of
  search clips). Writes the best overrides (a file for `embody-eval --params`) to --out.
- --loso: leave one subject out over the manifest. Per fold the search sees only the training
  subjects' clips (--iterations per fold, 40 by default, at --rates 60 by default), then the fold's
  held-out subject is scored with the start and with what was found. Folds run --jobs at a time.
  --out gets {held-out subject: overrides}. The start (the embody preset) was fitted to the clips
  directly in data/mocap/, so the start's held-out figure is unseen only for the subjects without a
  clip there (005); the note printed says so.
- --sensitivity SHARE: move each searched field of the start by -SHARE and +SHARE of its value,
  one at a time, and print the score change on the search and on the held-out clips.
"""

import argparse
import concurrent.futures
import io
import json
import os
import random
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import corpus  # noqa: E402

# Field: (low, high). Every field is a SolverParams float (core/include/embody/core/solver_params.h).
SEARCHED = {
    "leg_slack_ratio": (0.0, 0.06),
    "gait_swing_share": (0.5, 1.0),
    "gait_stance_lead_share": (0.1, 1.5),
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


def clip_set(eval_bin, clips, rates, what):
    """The clips and their seed-mode results at each rate (the win count's reference)."""
    seeds = {rate: run_eval(eval_bin, clips, {}, "seed", rate) for rate in rates}
    if any(v is None for v in seeds.values()):
        sys.exit(f"tune.py: embody-eval failed in seed mode on the {what} clips")
    return {"clips": clips, "seeds": seeds}


def score_pair(args, train, held, params, rates, min_wins):
    """(train score, its detail, held-out score): the held-out score has no win penalty."""
    s, detail = score(args.eval, train["clips"], params, train["seeds"], rates, min_wins,
                      args.win_penalty)
    if s == float("inf"):
        return s, detail, s
    h, _ = score(args.eval, held["clips"], params, held["seeds"], rates, 0, 0.0)
    return s, detail, h


def pair(s, h):
    return f"train {s:.3f} | held-out {h:.3f}"


def search(args, names, preset, start, train, held, rates, min_wins, iterations, log, out=None):
    """Local random search on the train clips. Returns (best overrides, train score, held-out
    score, held-out score of the start). Progress goes to `log`, every line with both scores."""
    rng = random.Random(args.seed)
    best = dict(start)
    best_score, best_detail, best_held = score_pair(args, train, held, best, rates, min_wins)
    start_held = best_held
    print(f"start: {pair(best_score, best_held)}  ({best_detail})", file=log, flush=True)
    for it in range(1, iterations + 1):
        cand = dict(best)
        for name in rng.sample(names, rng.choice([1, 1, 2, 3])):
            lo, hi = SEARCHED[name]
            current = cand.get(name, preset[name])
            if rng.random() < 0.15:
                value = rng.uniform(lo, hi)
            else:
                value = current + rng.gauss(0.0, 0.15 * (hi - lo))
            cand[name] = round(min(hi, max(lo, value)), 4)
        s, detail = score(args.eval, train["clips"], cand, train["seeds"], rates, min_wins,
                          args.win_penalty)
        if s < best_score:
            h, _ = score(args.eval, held["clips"], cand, held["seeds"], rates, 0, 0.0)
            best, best_score, best_detail, best_held = cand, s, detail, h
            print(f"[{it}/{iterations}] {pair(best_score, best_held)}  ({detail})", file=log,
                  flush=True)
            if out:
                with open(out, "w") as f:
                    json.dump(best, f, indent=2, sort_keys=True)
        elif it % 25 == 0:
            print(f"[{it}/{iterations}] best {pair(best_score, best_held)}", file=log, flush=True)
    print(f"best: {pair(best_score, best_held)}  ({best_detail})", file=log, flush=True)
    return best, best_score, best_held, start_held


def sensitivity(args, train, held, start, preset, rates, min_wins):
    """Each searched field moved by -share and +share of its value, one at a time."""
    start_score, detail, start_held = score_pair(args, train, held, start, rates, min_wins)
    print(f"start: {pair(start_score, start_held)}  ({detail})", flush=True)
    changes = []
    for name, (lo, hi) in SEARCHED.items():
        value = start.get(name, preset[name])
        if value == 0:
            continue  # a switch that is off: no relative move
        for sign in (-1.0, 1.0):
            cand = dict(start)
            cand[name] = round(value * (1.0 + sign * args.sensitivity), 6)
            s, detail, h = score_pair(args, train, held, cand, rates, min_wins)
            if s == float("inf"):
                print(f"{name} {cand[name]:g}: refused by embody-eval", flush=True)
                continue
            changes.append(s - start_score)
            print(f"{name} {cand[name]:g}: score {s:+.3f} ({s - start_score:+.3f}) | held-out "
                  f"{h:.3f} ({h - start_held:+.3f})  ({detail})", flush=True)
    if not changes:
        return
    ordered = sorted(abs(c) for c in changes)
    worse = sum(1 for c in changes if c > 0.5)
    print(f"sensitivity {args.sensitivity:g}: {len(changes)} moves, median |change| "
          f"{ordered[len(ordered) // 2]:.3f}, largest {ordered[-1]:.3f}, "
          f"{worse} worse by more than 0.5 (on the search clips)")


def bvh_in(folder):
    return sorted(os.path.join(folder, f) for f in os.listdir(folder) if f.endswith(".bvh"))


def default_heldout(clips, rows):
    """The manifest's clips of every subject that has no clip among `clips` (matched by name)."""
    by_name = {r["name"]: r for r in rows}
    names = [os.path.splitext(os.path.basename(c))[0] for c in clips]
    unknown = [n for n in names if n not in by_name]
    if unknown:
        sys.exit(f"tune.py: {unknown[0]} is not in the manifest, so its subject is unknown: give "
                 f"--heldout DIR (clips of subjects not searched on)")
    searched = {by_name[n]["subject"] for n in names}
    held = [r["path"] for r in rows if r["subject"] not in searched]
    if not held:
        sys.exit("tune.py: every subject of the manifest has a clip among the search clips, so "
                 "none is held out: give --heldout DIR or use --loso")
    return held, sorted(searched)


def run_fold(args, names, preset, start, rates, min_wins, iterations, fold):
    subject, train_rows, test_rows = fold
    log = io.StringIO()
    train_subjects = sorted({r["subject"] for r in train_rows})
    print(f"fold {subject}: searches on {len(train_rows)} clips of subjects "
          f"{', '.join(train_subjects)}; holds out {len(test_rows)} clips of subject {subject}",
          file=log)
    train = clip_set(args.eval, [r["path"] for r in train_rows], rates, "training")
    held = clip_set(args.eval, [r["path"] for r in test_rows], rates, "held-out")
    best, best_score, best_held, start_held = search(args, names, preset, start, train, held,
                                                     rates, min_wins, iterations, log)
    print(f"fold {subject} done: {pair(best_score, best_held)}", flush=True)
    return subject, best, best_score, best_held, start_held, log.getvalue()


def loso(args, names, preset, start, rates):
    try:
        rows = corpus.read_manifest(args.manifest)
    except (OSError, ValueError) as e:
        sys.exit(f"tune.py: {e}")
    folds = corpus.loso_folds(rows)
    if len(folds) < 2:
        sys.exit(f"tune.py: --loso needs clips of at least two subjects in {args.manifest}")
    iterations = 40 if args.iterations is None else args.iterations
    min_wins = 0 if args.min_wins is None else args.min_wins
    fit = corpus.embody_fit_subjects(rows)
    began = time.monotonic()
    print(f"leave one subject out: {len(folds)} folds, {iterations} iterations each at "
          f"{', '.join(f'{r:g}' for r in rates)} Hz, {args.jobs} at a time", flush=True)
    if fit:
        print(f"note: the start (the embody preset) was fitted to clips of subjects "
              f"{', '.join(fit)}; its held-out score is unseen only for the other subjects, and "
              f"a search from it starts from what those subjects taught it", flush=True)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        results = list(pool.map(
            lambda f: run_fold(args, names, preset, start, rates, min_wins, iterations, f), folds))
    found = {}
    print()
    for subject, best, _, _, _, log in results:
        print(log, end="")
        found[subject] = best
    print("\n| held-out subject | start: held out | found: train | found: held out | change |")
    print("|---|---|---|---|---|")
    for subject, _, best_score, best_held, start_held, _ in results:
        mark = " *" if subject in fit else ""
        print(f"| {subject}{mark} | {start_held:.3f} | {best_score:.3f} | {best_held:.3f} | "
              f"{best_held - start_held:+.3f} |")
    n = len(results)
    mean_start = sum(r[4] for r in results) / n
    mean_train = sum(r[2] for r in results) / n
    mean_held = sum(r[3] for r in results) / n
    print(f"| **mean over folds** | {mean_start:.3f} | {mean_train:.3f} | {mean_held:.3f} | "
          f"{mean_held - mean_start:+.3f} |")
    if fit:
        print("* the start was fitted to clips of this subject")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(found, f, indent=2, sort_keys=True)
        print(f"wrote {args.out}")
    print(f"tune.py: took {time.monotonic() - began:.1f} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--eval", required=True, help="path of the embody-eval executable")
    ap.add_argument("--clips", default="data/mocap", help="folder of .bvh clips (data/mocap)")
    ap.add_argument("--heldout", metavar="DIR",
                    help="folder of held-out clips (default: the manifest's clips of every "
                         "subject with no clip in --clips)")
    ap.add_argument("--manifest", default=corpus.DEFAULT_MANIFEST,
                    help="clips and their subjects (data/mocap/manifest.csv)")
    ap.add_argument("--loso", action="store_true",
                    help="leave one subject out over the manifest: search per fold on the "
                         "training subjects, score the held-out one")
    ap.add_argument("--jobs", type=int, default=2, help="--loso folds run at a time (2)")
    ap.add_argument("--start", help="JSON overrides to start from (default: the preset itself)")
    ap.add_argument("--iterations", type=int,
                    help="candidates tried (300; per fold with --loso: 40)")
    ap.add_argument("--rates", help="tick rates scored, Hz (30,60,90; with --loso: 60)")
    ap.add_argument("--min-wins", type=int,
                    help="clips on which embody must beat seed (8; with --loso: 0)")
    ap.add_argument("--win-penalty", type=float, default=2.0,
                    help="cm added to the score per clip short of --min-wins (2)")
    ap.add_argument("--freeze", default="",
                    help="comma-separated searched fields to leave at their start value")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", help="where the best overrides are written (needed for a search)")
    ap.add_argument("--sensitivity", type=float, metavar="SHARE",
                    help="instead of searching, move each searched field of the start preset by "
                         "-SHARE and +SHARE of its value (e.g. 0.05) and print how the score on "
                         "the search and on the held-out clips changes")
    args = ap.parse_args()
    if args.out is None and args.sensitivity is None and not args.loso:
        sys.exit("tune.py: --out is needed for a search (or give --sensitivity SHARE or --loso)")
    rates = [float(r) for r in (args.rates or ("60" if args.loso else "30,60,90")).split(",")]

    best = {}
    if args.start:
        with open(args.start) as f:
            best = json.load(f)
    frozen = {n for n in args.freeze.split(",") if n}
    unknown = frozen - set(SEARCHED)
    if unknown:
        sys.exit(f"tune.py: --freeze names fields that are not searched: {sorted(unknown)}")
    names = [n for n in SEARCHED if n not in frozen]
    # Where a searched field is not overridden, perturb the preset's own value.
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as pf:
        json.dump(best, pf)
    try:
        preset = json.loads(subprocess.run([args.eval, "--params", pf.name, "--print-params"],
                                           capture_output=True, text=True, check=True).stdout)
    finally:
        os.unlink(pf.name)
    if args.loso:
        loso(args, names, preset, best, rates)
        return

    clips = bvh_in(args.clips)
    if not clips:
        sys.exit(f"tune.py: no .bvh clips in {args.clips}")
    if args.heldout:
        held_clips = bvh_in(args.heldout)
        if not held_clips:
            sys.exit(f"tune.py: no .bvh clips in {args.heldout}")
        print(f"held out: {len(held_clips)} clips in {args.heldout}")
    else:
        try:
            rows = corpus.read_manifest(args.manifest)
        except (OSError, ValueError) as e:
            sys.exit(f"tune.py: {e}")
        held_clips, searched = default_heldout(clips, rows)
        print(f"held out: {len(held_clips)} manifest clips of the subjects not searched on "
              f"(searched: {', '.join(searched)})")
    train = clip_set(args.eval, clips, rates, "search")
    held = clip_set(args.eval, held_clips, rates, "held-out")
    min_wins = 8 if args.min_wins is None else args.min_wins
    if args.sensitivity is not None:
        sensitivity(args, train, held, best, preset, rates, min_wins)
        return
    iterations = 300 if args.iterations is None else args.iterations
    best, _, _, _ = search(args, names, preset, best, train, held, rates, min_wins, iterations,
                           sys.stdout, args.out)
    with open(args.out, "w") as f:
        json.dump(best, f, indent=2, sort_keys=True)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
