#!/usr/bin/env python3
"""Leave-one-subject-out accuracy of statue, seed and embody on every clip of data/mocap/manifest.csv.

    python3 tools/eval/heldout.py --eval build/ci/tools/eval/embody-eval

Runs embody-eval (--mode statue, seed, embody) on every clip, --jobs at a time, and prints Markdown
tables: each fold (one held-out subject), the mean over the folds, the same by category, and all
clips together. Columns (docs/accuracy.md, "Metrics"): lower-body, upper-body and all-joint MPJPE,
foot slide of the solved and of the captured feet and the share of foot-ticks on the floor,
skating at captured contact, cadence error, touch-down timing error, stance width and jitter
(solved / captured). Prints how long it took. --json FILE keeps every clip's metrics per mode.

Seed and statue are fitted to nothing, so every fold is held out for them. The embody preset was
fitted to the ten clips directly in data/mocap/ (manifest column in_embody_fit): a fold or category
holding clips of a subject it was fitted to is marked, and only the other subjects are unseen by it.
"""

import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import corpus  # noqa: E402

MODES = ("statue", "seed", "embody")
MEANED = ("mpjpe_lower_cm", "mpjpe_upper_cm", "mpjpe_all_cm", "foot_slide_solved_cm_s",
          "foot_slide_captured_cm_s", "floor_share_solved", "floor_share_captured",
          "skate_at_captured_contact_cm_s", "cadence_error_spm", "stance_width_solved_cm",
          "stance_width_captured_cm", "jitter_solved_m_s3", "jitter_captured_m_s3")
HEADER = ("| {group} | clips | mode | lower | upper | all | slide | slide GT | on floor | skate | "
          "cadence err | touch-down | width | jitter |")
LEGEND = """Columns: MPJPE lower body / upper body / all joints (cm); slide: foot slide of the solved feet,
slide GT: of the captured feet, each while that body has the foot on the floor (cm/s); on floor:
share of foot-ticks on the floor, solved / captured (%); skate: solved feet while the captured foot
is in contact (cm/s); cadence err: |solved - captured| steps per minute; touch-down: mean timing
error of matched touch-downs, ms (matched / captured steps); width: stance width solved / captured
(cm); jitter: solved / captured (m/s^3). Means are plain means over the clips of a row; a fold mean
is the mean of the folds' means."""


def honesty_note(fit_subjects):
    seen = ", ".join(fit_subjects)
    return (f"Held out: statue and seed are fitted to nothing, so every fold is held out for them. "
            f"The embody preset was fitted to the ten clips directly in data/mocap/ (subjects "
            f"{seen}): its rows marked * hold clips of a subject it was fitted to (in brackets: "
            f"how many of the row's clips are of such a subject, and how many are clips it was "
            f"fitted to); only the other subjects are unseen by it.")


def run_clip(eval_bin, mode, clip, tick_hz):
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = f.name
    try:
        proc = subprocess.run([eval_bin, "--mode", mode, "--tick-hz", str(tick_hz), "--json", out,
                               clip], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"embody-eval --mode {mode} {clip} failed: {proc.stderr.strip()}")
        with open(out) as f:
            return json.load(f)["clips"][0]["metrics"]
    finally:
        os.unlink(out)


def evaluate(eval_bin, rows, tick_hz, jobs):
    """{mode: {clip name: metrics}} for every row and mode."""
    results = {mode: {} for mode in MODES}
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_clip, eval_bin, mode, r["path"], tick_hz): (mode, r["name"])
                   for mode in MODES for r in rows}
        for future in concurrent.futures.as_completed(futures):
            mode, name = futures[future]
            results[mode][name] = future.result()
    return results


def mean_of(metrics):
    """The mean of MEANED over clips; touch-down error averaged over matched touch-downs."""
    m = {k: sum(c[k] for c in metrics) / len(metrics) for k in MEANED}
    matched = sum(c["touchdowns_matched"] for c in metrics)
    m["touchdown_error_ms"] = (sum(c["touchdown_error_ms"] * c["touchdowns_matched"]
                                   for c in metrics) / matched) if matched else None
    m["touchdowns_matched"] = matched
    m["steps_captured"] = sum(c["steps_captured"] for c in metrics)
    return m


def mean_of_means(means):
    m = {k: sum(x[k] for x in means) / len(means) for k in MEANED}
    tds = [x for x in means if x["touchdown_error_ms"] is not None]
    m["touchdown_error_ms"] = sum(x["touchdown_error_ms"] for x in tds) / len(tds) if tds else None
    m["touchdowns_matched"] = sum(x["touchdowns_matched"] for x in means)
    m["steps_captured"] = sum(x["steps_captured"] for x in means)
    return m


def row(group, clips, mode, m, mark=""):
    td = ("—" if m["touchdown_error_ms"] is None else f"{m['touchdown_error_ms']:.0f}") + \
        f" ({m['touchdowns_matched']}/{m['steps_captured']})"
    cells = [group, str(clips), mode + mark,
             f"{m['mpjpe_lower_cm']:.1f}", f"{m['mpjpe_upper_cm']:.1f}", f"{m['mpjpe_all_cm']:.1f}",
             f"{m['foot_slide_solved_cm_s']:.1f}", f"{m['foot_slide_captured_cm_s']:.1f}",
             f"{100 * m['floor_share_solved']:.0f} / {100 * m['floor_share_captured']:.0f}",
             f"{m['skate_at_captured_contact_cm_s']:.1f}", f"{m['cadence_error_spm']:.1f}", td,
             f"{m['stance_width_solved_cm']:.0f} / {m['stance_width_captured_cm']:.0f}",
             f"{m['jitter_solved_m_s3']:.0f} / {m['jitter_captured_m_s3']:.0f}"]
    return "| " + " | ".join(cells) + " |"


def header(group):
    h = HEADER.format(group=group)
    return h + "\n" + "|" + "---|" * (h.count("|") - 1)


def seen_mark(group_rows, fit_subjects):
    """For embody rows: how many of the row's clips are of a subject the preset was fitted to, and
    how many are clips it was fitted to; nothing when none is."""
    seen = sum(1 for r in group_rows if r["subject"] in fit_subjects)
    fitted = sum(1 for r in group_rows if r["in_embody_fit"] == "yes")
    return "" if seen == 0 else f"* (seen {seen}/{len(group_rows)}, fitted {fitted})"


def tables(rows, results, fit_subjects):
    out = []
    out.append("### Leave one subject out: each fold is one held-out subject\n")
    out.append(header("held-out subject"))
    fold_means = {mode: [] for mode in MODES}
    for subject, _, test in corpus.loso_folds(rows):
        for mode in MODES:
            m = mean_of([results[mode][r["name"]] for r in test])
            fold_means[mode].append(m)
            mark = seen_mark(test, fit_subjects) if mode == "embody" else ""
            out.append(row(subject, len(test), mode, m, mark))
    for mode in MODES:
        mark = seen_mark(rows, fit_subjects) if mode == "embody" else ""
        out.append(row("**mean over folds**", len(rows), mode, mean_of_means(fold_means[mode]),
                       mark))
    out.append("")
    out.append("### By category (all subjects)\n")
    out.append(header("category"))
    for category in sorted({r["category"] for r in rows}):
        group = [r for r in rows if r["category"] == category]
        for mode in MODES:
            mark = seen_mark(group, fit_subjects) if mode == "embody" else ""
            out.append(row(category, len(group), mode,
                           mean_of([results[mode][r["name"]] for r in group]), mark))
    out.append("")
    out.append("### All clips\n")
    out.append(header("set"))
    unseen = [r for r in rows if r["subject"] not in fit_subjects]
    for mode in MODES:
        mark = seen_mark(rows, fit_subjects) if mode == "embody" else ""
        out.append(row("all", len(rows), mode, mean_of([results[mode][r["name"]] for r in rows]),
                       mark))
    if unseen:
        label = "unseen by embody (" + ", ".join(sorted({r["subject"] for r in unseen})) + ")"
        for mode in MODES:
            out.append(row(label, len(unseen), mode,
                           mean_of([results[mode][r["name"]] for r in unseen])))
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--eval", required=True, help="path of the embody-eval executable")
    ap.add_argument("--manifest", default=corpus.DEFAULT_MANIFEST,
                    help="the clips, their subjects and categories (data/mocap/manifest.csv)")
    ap.add_argument("--jobs", type=int, default=2, help="clips evaluated at a time (2)")
    ap.add_argument("--tick-hz", type=float, default=60.0, help="solver tick rate, Hz (60)")
    ap.add_argument("--json", help="write every clip's metrics per mode to this file")
    args = ap.parse_args()
    start = time.monotonic()
    try:
        rows = corpus.read_manifest(args.manifest)
    except (OSError, ValueError) as e:
        sys.exit(f"heldout.py: {e}")
    if not rows:
        sys.exit(f"heldout.py: no clips in {args.manifest}")
    fit_subjects = corpus.embody_fit_subjects(rows)
    try:
        results = evaluate(args.eval, rows, args.tick_hz, max(1, args.jobs))
    except RuntimeError as e:
        sys.exit(f"heldout.py: {e}")
    print(f"heldout.py: {len(rows)} clips, {len(corpus.subjects(rows))} subjects, modes "
          f"{', '.join(MODES)}, {args.tick_hz:g} Hz\n")
    print(honesty_note(fit_subjects) + "\n")
    print(tables(rows, results, fit_subjects))
    print("\n" + LEGEND)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1, sort_keys=True)
    print(f"\nheldout.py: took {time.monotonic() - start:.1f} s with --jobs {args.jobs}")


if __name__ == "__main__":
    main()
