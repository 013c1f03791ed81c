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
solved feet's skating beside the captured feet's (cm/s), and writes every clip's metrics to --json.
"""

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


def run(eval_path, mode, clips, db_paths, subject, tick_hz, extra, db_weights=None):
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = f.name
    cmd = [eval_path, "--mode", mode, "--tick-hz", str(tick_hz), "--json", out] + extra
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


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--eval", required=True, help="the embody-eval binary")
    ap.add_argument("--clips", nargs="+", required=True, help="BVH files or folders of them")
    ap.add_argument("--modes", nargs="+", default=["seed", "embody", "match"])
    ap.add_argument("--tick-hz", type=float, default=60.0)
    ap.add_argument("--params", help="embody-eval --params FILE for every mode (overrides)")
    ap.add_argument("--db-weights", help="embody-eval --db-weights FILE for the match mode")
    ap.add_argument("--json", help="write every clip's metrics per mode here")
    args = ap.parse_args()

    clips = clips_in(args.clips)
    subjects = sorted({subject_of(c) for c in clips})
    extra = ["--params", args.params] if args.params else []
    results = {m: {} for m in args.modes}  # mode -> subject -> [clip json]
    for subject in subjects:
        held = [c for c in clips if subject_of(c) == subject]
        for mode in args.modes:
            results[mode][subject] = run(args.eval, mode, held, args.clips, subject, args.tick_hz,
                                         extra, args.db_weights)

    def column(mode, subject, key):
        rows = results[mode][subject] if subject else [
            c for s in subjects for c in results[mode][s]]
        return [c["metrics"][key] for c in rows]

    header = "held out (clips)"
    print(f"lower-body MPJPE, cm (upper-body MPJPE, cm; foot skating solved/captured, cm/s), "
          f"{args.tick_hz:g} Hz")
    print(f"{header:<18}" + "".join(f"{m:>26}" for m in args.modes))
    for subject in subjects + [None]:
        n = len(column(args.modes[0], subject, "mpjpe_lower_cm"))
        label = f"{subject or 'all'} ({n})"
        cells = []
        for mode in args.modes:
            lower = mean(column(mode, subject, "mpjpe_lower_cm"))
            upper = mean(column(mode, subject, "mpjpe_upper_cm"))
            skate = mean(column(mode, subject, "foot_skate_cm_s"))
            skate_gt = mean(column(mode, subject, "foot_skate_captured_cm_s"))
            cells.append(f"{lower:5.1f} ({upper:4.1f}; {skate:4.1f}/{skate_gt:4.1f})")
        print(f"{label:<18}" + "".join(f"{c:>26}" for c in cells))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
