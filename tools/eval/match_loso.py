#!/usr/bin/env python3
"""Leave one subject out: the match gait beside the rules, per held-out subject.

    python3 tools/eval/match_loso.py --eval build/ci/tools/eval/embody-eval \
        --clips data/mocap data/mocap/corpus

For each subject (the three digits after cc_ or cmu in a clip's name) it runs embody-eval on that
subject's clips once per mode. For `match` the database is built from every other subject's clips
(--db-exclude-subject), so the held-out subject is never in it; seed and embody need no database
(their parameters were fitted on data/mocap, which includes clips of every subject but 005: their
figures on those subjects are not held out in the same sense). Prints, per held-out subject and
over all clips (the mean over clips), the mean lower-body MPJPE, upper-body MPJPE (cm) and the
foot slide of the solved feet beside the captured feet's (cm/s, each body's feet while that body
has them on the floor); then, over all clips per mode, the gait figures of the project's targets (foot
slide, skating at captured contact, cadence error, stance width, jitter, each beside the
captured); and writes every clip's metrics to --json.

`statue` (always printed) is no solver: each clip's captured first-tick body carried rigidly under
the HMD, turning with the HMD's heading, the lower body at its first-tick heights (the definition of
embody-eval --mode statue on the eval branch, computed here from embody-eval --dump). With
--manifest (data/mocap/manifest.csv: file,subject,category,...) it also prints the mean per
category, the cadence on the locomotion clips (by the contact rule, and at 60 Hz from the ankles'
motion, moving_steps, per mode and held-out subject) and the share of clips that are not dance on
which match beats the statue.
"""

import csv
import math

import argparse
import json
import os
import subprocess
import sys
import tempfile


def subject_of(path):
    name = os.path.basename(path)
    for prefix in ("cc_", "cmu"):
        digits = name[len(prefix):len(prefix) + 3]
        if name.startswith(prefix) and digits.isdigit():
            return digits
    return ""


def clips_in(paths):
    files = []
    for path in paths:
        if os.path.isdir(path):
            files += sorted(os.path.join(path, f) for f in os.listdir(path) if f.endswith(".bvh"))
        else:
            files.append(path)
    return files


LOWER = ["pelvis", "leftHip", "rightHip", "leftKnee", "rightKnee", "leftAnkle", "rightAnkle",
         "leftToe", "rightToe"]


def heading(qw, qx, qy, qz, previous):
    # The HMD's -Z turned into world space; its yaw about +Y (0 facing -Z).
    fx = -2.0 * (qx * qz + qw * qy)
    fz = -(1.0 - 2.0 * (qx * qx + qy * qy))
    if fx * fx + fz * fz < 0.01:
        return previous
    return math.atan2(-fx, -fz)


def dump_by_clip(dump_path):
    """An embody-eval --dump's rows (dicts by column), per clip, in tick order."""
    rows = {}
    with open(dump_path) as f:
        for row in csv.DictReader(f):
            rows.setdefault(row["clip"], []).append(row)
    return rows


def statue_lower_cm(dump_path):
    """Per clip: the statue's lower-body MPJPE (cm) from an embody-eval --dump."""
    result = {}
    for clip, ticks in dump_by_clip(dump_path).items():
        first = ticks[0]
        hmd0 = [float(first["hmd_" + a]) for a in "xyz"]
        q = lambda r: [float(r["hmd_q" + a]) for a in "wxyz"]
        h0 = heading(*q(first), 0.0)
        h = h0
        total, count = 0.0, 0
        for r in ticks:
            h = heading(*q(r), h)
            a = h - h0
            c, s = math.cos(a), math.sin(a)
            hmd = [float(r["hmd_" + k]) for k in "xyz"]
            for j in LOWER:
                x0, y0, z0 = (float(first[f"cap_{j}_{k}"]) - (hmd0[i] if k != "y" else 0.0)
                              for i, k in enumerate("xyz"))
                px = hmd[0] + x0 * c + z0 * s
                pz = hmd[2] - x0 * s + z0 * c
                gx, gy, gz = (float(r[f"cap_{j}_{k}"]) for k in "xyz")
                total += math.sqrt((px - gx) ** 2 + (y0 - gy) ** 2 + (pz - gz) ** 2)
                count += 1
        result[clip] = 100.0 * total / count
    return result


def moving_steps(dump_path):
    """Per clip: steps of the captured and the solved ankles, each a run of at least 5 ticks in
    which an ankle moves horizontally faster than 0.5 m/s (continuing while above 0.25 m/s) and
    covers 10 cm or more; from an embody-eval --dump at 60 Hz. Unlike the contact rule it needs no
    floor, so it sees the captured steps the contact rule misses on a sloping capture floor."""
    result = {}
    for clip, ticks in dump_by_clip(dump_path).items():
        counts = {}
        for who in ("cap", "sol"):
            n = 0
            for side in ("left", "right"):
                xz = [(float(r[f"{who}_{side}Ankle_x"]), float(r[f"{who}_{side}Ankle_z"]))
                      for r in ticks]
                speed = [0.0] + [60.0 * math.dist(xz[i], xz[i - 1]) for i in range(1, len(xz))]
                i = 0
                while i < len(speed):
                    if speed[i] <= 0.5:
                        i += 1
                        continue
                    j, covered = i, 0.0
                    while j < len(speed) and speed[j] > 0.25:
                        covered += speed[j] / 60.0
                        j += 1
                    n += j - i >= 5 and covered >= 0.1
                    i = j
            counts[who] = n
        result[clip] = counts
    return result


def motion_cadence_error(rows):
    """The cadence error of clips' floor-free step counts (moving_steps, in each row's metrics:
    moving_steps_solved, moving_steps_captured, ticks at 60 Hz): the sum over the clips of
    |solved - captured| steps per minute over the sum of the captured steps per minute, as a share
    (None when the clips have no captured step)."""
    error = captured = 0.0
    for c in rows:
        m = c["metrics"]
        minutes = m["ticks"] / 3600.0
        error += abs(m["moving_steps_solved"] - m["moving_steps_captured"]) / minutes
        captured += m["moving_steps_captured"] / minutes
    return error / captured if captured > 0 else None


def run(eval_path, mode, clips, db_paths, subject, tick_hz, extra, db_weights=None, dump=None):
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = f.name
    cmd = [eval_path, "--mode", mode, "--tick-hz", str(tick_hz), "--json", out] + extra
    if dump:
        cmd += ["--dump", dump]
    if mode == "match":
        for p in db_paths:
            cmd += ["--db", p]
        cmd += ["--db-exclude-subject", subject]
        if db_weights:
            cmd += ["--db-weights", db_weights]
    proc = subprocess.run(cmd + clips, capture_output=True, text=True)
    if proc.returncode != 0 or "warning" in proc.stderr:
        sys.exit(f"match_loso: {' '.join(cmd)} failed:\n{proc.stderr}")
    with open(out) as f:
        doc = json.load(f)
    os.unlink(out)
    return doc["clips"]


def mean(values):
    return sum(values) / len(values) if values else float("nan")


def nested(args, clips, subjects):
    """Leave one subject out around the choice of one parameter (--nested FIELD=V1,V2,...)."""
    field, _, values = args.nested.partition("=")
    values = [float(v) for v in values.split(",") if v]
    if not field or not values:
        sys.exit("match_loso: --nested wants FIELD=V1,V2,... (e.g. match_pelvis_share=0,0.5,1)")
    lower = {}  # value -> subject -> [lower-body MPJPE per clip]
    for value in values:
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump({field: value}, f)
            params = f.name
        lower[value] = {}
        for subject in subjects:
            held = [c for c in clips if subject_of(c) == subject]
            rows = run(args.eval, "match", held, args.clips, subject, args.tick_hz,
                       ["--params", params], args.db_weights)
            lower[value][subject] = [c["metrics"]["mpjpe_lower_cm"] for c in rows]
        os.unlink(params)
    every = lambda value, keep: [x for s in subjects if keep(s) for x in lower[value][s]]
    print(f"lower-body MPJPE, cm, all {sum(len(lower[values[0]][s]) for s in subjects)} clips "
          f"held out, {field} fixed:")
    for value in values:
        print(f"  {value:g}: {mean(every(value, lambda s: True)):.2f}")
    chosen = []
    for subject in subjects:
        best = min(values, key=lambda v: mean(every(v, lambda s: s != subject)))
        chosen += lower[best][subject]
        print(f"  fold {subject}: the other subjects choose {best:g}")
    print(f"  chosen fold by fold: {mean(chosen):.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--eval", required=True, help="the embody-eval binary")
    ap.add_argument("--clips", nargs="+", required=True, help="BVH files or folders of them")
    ap.add_argument("--modes", nargs="+", default=["seed", "embody", "match"])
    ap.add_argument("--tick-hz", type=float, default=60.0)
    ap.add_argument("--params", help="embody-eval --params FILE for every mode (overrides)")
    ap.add_argument("--db-weights", help="embody-eval --db-weights FILE for the match mode")
    ap.add_argument("--manifest", help="file,subject,category CSV (data/mocap/manifest.csv)")
    ap.add_argument("--json", help="write every clip's metrics per mode here")
    ap.add_argument("--nested", metavar="FIELD=V1,V2,...",
                    help="choose a SolverParams field of the match mode fold by fold: for each "
                    "held-out subject, the value with the lowest lower-body MPJPE over the other "
                    "subjects' held-out clips; prints each fold's choice and the figure with it "
                    "(nothing else)")
    ap.add_argument("--subset", help="a folder of the clips: also print the means over its clips "
                    "alone (data/mocap/corpus: the 43 clips no preset's parameters were fitted to)")
    args = ap.parse_args()

    clips = clips_in(args.clips)
    subjects = sorted({subject_of(c) for c in clips})
    if args.nested:
        nested(args, clips, subjects)
        return
    extra = ["--params", args.params] if args.params else []
    results = {m: {} for m in args.modes}  # mode -> subject -> [clip json]
    results["statue"] = {}
    # One dump per mode: the statue is computed from the first one, the floor-free step counts
    # (moving_steps, at 60 Hz) from each.
    dumps = {m: tempfile.NamedTemporaryFile(suffix=".csv", delete=False).name for m in args.modes}
    for subject in subjects:
        held = [c for c in clips if subject_of(c) == subject]
        for mode in args.modes:
            results[mode][subject] = run(args.eval, mode, held, args.clips, subject, args.tick_hz,
                                         extra, args.db_weights, dumps[mode])
            if args.tick_hz == 60.0:
                steps = moving_steps(dumps[mode])
                for c in results[mode][subject]:
                    c["metrics"]["moving_steps_captured"] = steps[c["clip"]]["cap"]
                    c["metrics"]["moving_steps_solved"] = steps[c["clip"]]["sol"]
        statue = statue_lower_cm(dumps[args.modes[0]])
        results["statue"][subject] = [
            {"clip": c["clip"], "metrics": {"mpjpe_lower_cm": statue[c["clip"]]}}
            for c in results[args.modes[0]][subject]]
    for path in dumps.values():
        os.unlink(path)

    def column(mode, subject, key):
        rows = results[mode][subject] if subject else [
            c for s in subjects for c in results[mode][s]]
        return [c["metrics"][key] for c in rows]

    header = "held out (clips)"
    print(f"lower-body MPJPE, cm (upper-body MPJPE, cm; foot slide solved/captured, cm/s), "
          f"{args.tick_hz:g} Hz")
    print(f"{header:<18}{'statue':>8}" + "".join(f"{m:>26}" for m in args.modes))
    for subject in subjects + [None]:
        n = len(column(args.modes[0], subject, "mpjpe_lower_cm"))
        label = f"{subject or 'all'} ({n})"
        cells = [f"{mean(column('statue', subject, 'mpjpe_lower_cm')):8.1f}"]
        for mode in args.modes:
            lower = mean(column(mode, subject, "mpjpe_lower_cm"))
            upper = mean(column(mode, subject, "mpjpe_upper_cm"))
            skate = mean(column(mode, subject, "foot_slide_solved_cm_s"))
            skate_gt = mean(column(mode, subject, "foot_slide_captured_cm_s"))
            cells.append(f"{lower:26.1f} ({upper:4.1f}; {skate:5.1f}/{skate_gt:4.1f})"[-26:])
        print(f"{label:<18}" + "".join(cells))
    print("\nall clips: solved / captured (cadence: mean |error| / mean captured, steps per minute)")
    print(f"{'mode':<8}{'slide cm/s':>14}{'skate cm/s':>14}{'cadence':>12}{'width cm':>12}"
          f"{'jitter m/s3':>14}{'float cm':>10}")
    for mode in args.modes:
        m = lambda key: mean(column(mode, None, key))
        print(f"{mode:<8}"
              f"{m('foot_slide_solved_cm_s'):7.1f} /{m('foot_slide_captured_cm_s'):5.1f}"
              f"{m('skate_at_captured_contact_cm_s'):7.1f} /{m('captured_speed_at_contact_cm_s'):5.1f}"
              f"{m('cadence_error_spm'):6.1f} /{m('cadence_captured_spm'):4.0f}"
              f"{m('stance_width_solved_cm'):6.1f} /{m('stance_width_captured_cm'):4.1f}"
              f"{m('jitter_solved_m_s3'):7.0f} /{m('jitter_captured_m_s3'):5.0f}"
              f"{m('float_cm'):10.1f}")
    if args.manifest:
        category = {}
        with open(args.manifest) as f:
            for row in csv.DictReader(f):
                name = os.path.basename(row["file"])[:-4]
                category[name] = row["category"]
        lower = {m: {c["clip"]: c["metrics"]["mpjpe_lower_cm"]
                     for s in subjects for c in results[m][s]} for m in ["statue"] + args.modes}
        print(f"\nby category (all subjects held out), lower-body MPJPE, cm")
        print(f"{'category (clips)':<22}" + "".join(f"{m:>9}" for m in ["statue"] + args.modes))
        for cat in sorted(set(category[c] for c in lower["statue"])):
            names = [c for c in lower["statue"] if category[c] == cat]
            print(f"{cat + f' ({len(names)})':<22}" + "".join(
                f"{mean([lower[m][c] for c in names]):9.1f}" for m in ["statue"] + args.modes))
        # Cadence where there is a cadence: the locomotion clips in which the captured feet take
        # steps (the contact rule finds none in the run, whose feet never slow to 0.3 m/s).
        locomotion = {"walk", "run", "turn", "side/back step"}
        print("\ncadence on locomotion (walk, run, turn, side/back step clips with captured steps)")
        for mode in args.modes:
            rows = [c for s in subjects for c in results[mode][s]
                    if category[c["clip"]] in locomotion and c["metrics"]["steps_captured"] > 0]
            error = sum(c["metrics"]["cadence_error_spm"] for c in rows)
            captured = sum(c["metrics"]["cadence_captured_spm"] for c in rows)
            solved = sum(c["metrics"]["steps_solved"] for c in rows)
            steps = sum(c["metrics"]["steps_captured"] for c in rows)
            print(f"{mode:<8} {len(rows)} clips: mean |error| {error / len(rows):5.1f} of "
                  f"{captured / len(rows):5.1f} steps/min ({100 * error / captured:3.0f} %); "
                  f"steps {solved} solved, {steps} captured")
        if args.tick_hz == 60.0:
            # The same cadence from the floor-free step counts (moving_steps), one rule for the
            # solved and the captured ankles: the contact rule misses captured steps on a sloping
            # capture floor, and on clips of 3 s one step is a quarter of the cadence.
            print("cadence on locomotion from the ankles' motion (steps: runs of >= 5 ticks above "
                  "0.5 m/s covering >= 10 cm), |solved - captured| / captured steps per minute, "
                  "by held-out subject:")
            print(f"{'mode':<8}" + "".join(f"{s:>10}" for s in subjects) + f"{'all':>10}")
            for mode in args.modes:
                cells = []
                for group in [[s] for s in subjects] + [subjects]:
                    share = motion_cadence_error([c for s in group for c in results[mode][s]
                                                  if category[c["clip"]] in locomotion])
                    cells.append(f"{100 * share:9.0f}%" if share is not None else f"{'-':>10}")
                print(f"{mode:<8}" + "".join(cells))
            if "match" in args.modes:
                print("match's steps so counted, solved / captured:")
                for subject in subjects:
                    rows = [c for c in results["match"][subject]
                            if category[c["clip"]] in locomotion]
                    if rows:
                        same = sum(c["metrics"]["moving_steps_solved"] ==
                                   c["metrics"]["moving_steps_captured"] for c in rows)
                        print(f"  {subject}: {sum(c['metrics']['moving_steps_solved'] for c in rows)}"
                              f" / {sum(c['metrics']['moving_steps_captured'] for c in rows)} in "
                              f"{len(rows)} clips ({same} with the same count)")
        if "match" in args.modes:
            rest = [c for c in lower["statue"] if category[c] != "dance"]
            wins = sum(lower["match"][c] < lower["statue"][c] for c in rest)
            print(f"match beats the statue on {wins} of {len(rest)} clips that are not dance")
    if args.subset:
        names = {os.path.basename(c)[:-4] for c in clips_in([args.subset])}
        print(f"\nthe {len(names)} clips of {args.subset} alone (each held out as above)")
        print(f"{'mode':<8}{'lower cm':>10}{'upper cm':>10}{'slide cm/s':>12}{'beats statue':>14}")
        statue = {c["clip"]: c["metrics"]["mpjpe_lower_cm"]
                  for s in subjects for c in results["statue"][s]}
        print(f"{'statue':<8}{mean([statue[n] for n in names if n in statue]):10.1f}")
        for mode in args.modes:
            rows = [c for s in subjects for c in results[mode][s] if c["clip"] in names]
            wins = sum(c["metrics"]["mpjpe_lower_cm"] < statue[c["clip"]] for c in rows)
            print(f"{mode:<8}{mean([c['metrics']['mpjpe_lower_cm'] for c in rows]):10.1f}"
                  f"{mean([c['metrics']['mpjpe_upper_cm'] for c in rows]):10.1f}"
                  f"{mean([c['metrics']['foot_slide_solved_cm_s'] for c in rows]):12.1f}"
                  f"{wins:>9} / {len(rows)}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
