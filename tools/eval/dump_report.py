#!/usr/bin/env python3
"""Where the solved body's error is, per clip, from an `embody-eval --dump FILE.csv`.

    build/ci/tools/eval/embody-eval --dump /tmp/embody.csv data/mocap/*.bvh
    python3 tools/eval/dump_report.py /tmp/embody.csv [--clip PREFIX]

For each clip it prints:
  - per lower-body joint: the mean position error (cm) and its mean offset solved - captured in
    the captured pelvis' frame (across = towards the captured left hip, up, forward), cm;
  - the knee flexion (degrees, median over the clip) of the captured and the solved legs, and
    their thigh + shank lengths;
  - the hands' swing against the feet: the correlation of the wrists' fore-aft separation (left
    minus right, along the HMD heading) with the captured ankles' (and with the solved ankles'),
    and the lag (ms) at which the hands' separation best predicts the captured feet's (positive:
    the feet follow the hands);
  - the phase of the solved feet against the captured: the shift, after the first second, at
    which their fore-aft separations correlate best;
  - the jitter (AGRoL's, m/s^3) of the pelvis, knees, shoulders and elbows, solved over captured;
  - how low the pelvis goes and how little the head stays above it, captured and solved;
  - the 99th percentile of the knees' jerk (m/s^3, the third finite difference x fps^3), captured
    and solved;
  - what-ifs for the lower body's MPJPE (cm): as solved; with the captured feet (ankles and toes
    replaced, the knees re-solved by two-bone IK from the solved hip joints, with the solved
    thigh and shank lengths, bending the way the solved knee bends); with the captured pelvis
    (the solved lower body moved by the pelvis' error); with both. They bound what better foot
    placement, or a better pelvis, could buy with this body model.
With more than one clip, a last line gives the what-ifs' means over the clips.
Standard library only; the dump's columns are named in docs/accuracy.md.
"""
import argparse
import csv
import math
import statistics
import sys
from collections import OrderedDict

LOWER = ["pelvis", "leftHip", "rightHip", "leftKnee", "rightKnee", "leftAnkle", "rightAnkle",
         "leftToe", "rightToe"]
JITTER_JOINTS = ["pelvis", "leftKnee", "rightKnee", "leftShoulder", "rightShoulder", "leftElbow",
                 "rightElbow"]


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a):
    return math.sqrt(dot(a, a))


def unit_flat(a):
    length = math.hypot(a[0], a[2])
    return (a[0] / length, 0.0, a[2] / length) if length > 1e-9 else (0.0, 0.0, 1.0)


def rotate(q, v):
    """Unit quaternion (w, x, y, z) applied to v."""
    w, x, y, z = q
    u = (x, y, z)
    t = (2 * (u[1] * v[2] - u[2] * v[1]), 2 * (u[2] * v[0] - u[0] * v[2]),
         2 * (u[0] * v[1] - u[1] * v[0]))
    c = (u[1] * t[2] - u[2] * t[1], u[2] * t[0] - u[0] * t[2], u[0] * t[1] - u[1] * t[0])
    return (v[0] + w * t[0] + c[0], v[1] + w * t[1] + c[1], v[2] + w * t[2] + c[2])


def correlation(xs, ys):
    if len(xs) < 3:
        return float("nan")
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    sxx = sum((x - mx) ** 2 for x in xs)
    syy = sum((y - my) ** 2 for y in ys)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")


def percentile(values, share):
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(share * len(ordered)))] if ordered else float("nan")


def lag_of_best_fit(xs, ys, max_lag, sign):
    """The shift (samples; positive: ys behind xs) at which sign * correlation(xs, ys) is
    greatest, and that correlation."""
    n = min(len(xs), len(ys))
    best_lag, best = 0, float("-inf")
    for lag in range(-max_lag, max_lag + 1):
        a = xs[max(0, -lag):n - max(0, lag)]
        b = ys[max(0, lag):n - max(0, -lag)]
        r = sign * correlation(a, b)
        if r > best:
            best_lag, best = lag, r
    return best_lag, best


def jerks(points, dt):
    """Per tick, the norm of the third finite difference x fps^3 (m/s^3)."""
    return [norm(tuple(points[i][k] - 3 * points[i - 1][k] + 3 * points[i - 2][k] - points[i - 3][k]
                       for k in range(3))) / dt ** 3 for i in range(3, len(points))]


def mean_jerk(points, dt):
    """AGRoL's jitter of one joint: the mean of jerks()."""
    values = jerks(points, dt)
    return statistics.fmean(values) if values else 0.0


def read_dump(path):
    clips = OrderedDict()
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            clips.setdefault(row["clip"], []).append(row)
    return clips


def point(row, body, joint):
    return tuple(float(row[f"{body}_{joint}_{a}"]) for a in "xyz")


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(a, k):
    return (a[0] * k, a[1] * k, a[2] * k)


def knee_by_ik(hip, ankle, thigh, shank, bend_towards):
    """Two-bone IK: the knee for a leg from `hip` to `ankle`, bending towards `bend_towards`."""
    reach = sub(ankle, hip)
    d = norm(reach)
    if d < 1e-9:
        return add(hip, (0.0, -thigh, 0.0))
    along = scale(reach, 1.0 / d)
    d = min(max(d, abs(thigh - shank) + 1e-6), thigh + shank - 1e-6)
    cos_hip = (thigh * thigh + d * d - shank * shank) / (2.0 * thigh * d)
    sin_hip = math.sqrt(max(0.0, 1.0 - cos_hip * cos_hip))
    pole = sub(bend_towards, hip)
    perp = sub(pole, scale(along, dot(pole, along)))
    length = norm(perp)
    perp = scale(perp, 1.0 / length) if length > 1e-9 else (0.0, 0.0, 1.0)
    return add(hip, add(scale(along, thigh * cos_hip), scale(perp, thigh * sin_hip)))


def what_ifs(rows):
    """Lower-body MPJPE (cm): solved, with the captured feet, with the captured pelvis, both."""
    sums = [0.0, 0.0, 0.0, 0.0]
    for r in rows:
        cap = {j: point(r, "cap", j) for j in LOWER}
        sol = {j: point(r, "sol", j) for j in LOWER}
        feet = dict(sol)
        for side in ("left", "right"):
            hip, knee, ankle = sol[side + "Hip"], sol[side + "Knee"], sol[side + "Ankle"]
            thigh, shank = norm(sub(knee, hip)), norm(sub(ankle, knee))
            feet[side + "Ankle"] = cap[side + "Ankle"]
            feet[side + "Toe"] = cap[side + "Toe"]
            feet[side + "Knee"] = knee_by_ik(hip, cap[side + "Ankle"], thigh, shank, knee)
        shift = sub(cap["pelvis"], sol["pelvis"])
        moved = {j: add(p, shift) for j, p in sol.items()}
        both = {j: (cap[j] if j.endswith(("Ankle", "Toe")) else p) for j, p in moved.items()}
        for side in ("left", "right"):
            hip, knee = moved[side + "Hip"], moved[side + "Knee"]
            thigh = norm(sub(sol[side + "Knee"], sol[side + "Hip"]))
            shank = norm(sub(sol[side + "Ankle"], sol[side + "Knee"]))
            both[side + "Knee"] = knee_by_ik(hip, cap[side + "Ankle"], thigh, shank, knee)
        for k, body in enumerate((sol, feet, moved, both)):
            sums[k] += statistics.fmean(norm(sub(body[j], cap[j])) for j in LOWER)
    return [100.0 * s / len(rows) for s in sums]


WHAT_IF_LABELS = ("solved", "with the captured feet", "with the captured pelvis", "with both")


def report(name, rows, out):
    n = len(rows)
    if n < 4:
        print(f"{name}: {n} ticks, too few", file=out)
        return None
    dt = float(rows[1]["t_s"]) - float(rows[0]["t_s"])
    print(f"{name} ({n} ticks)", file=out)
    # Error per joint in the captured pelvis' frame.
    frames = []
    for r in rows:
        across = unit_flat(sub(point(r, "cap", "leftHip"), point(r, "cap", "rightHip")))
        forward = (-across[2], 0.0, across[0])  # the left hip turned a quarter to the front
        frames.append((across, (0.0, 1.0, 0.0), forward))
    parts = []
    for joint in LOWER:
        errors, offsets = [], [0.0, 0.0, 0.0]
        for r, axes in zip(rows, frames):
            d = sub(point(r, "sol", joint), point(r, "cap", joint))
            errors.append(norm(d))
            for k in range(3):
                offsets[k] += dot(d, axes[k]) / n
        parts.append(f"{joint} {100 * statistics.fmean(errors):.1f} "
                     f"({100 * offsets[0]:+.0f},{100 * offsets[1]:+.0f},{100 * offsets[2]:+.0f})")
    print("  error cm (across, up, forward): " + "; ".join(parts), file=out)
    # Knee flexion and leg length.
    for body in ("cap", "sol"):
        flexion, lengths = [], []
        for r in rows:
            for side in ("left", "right"):
                hip, knee, ankle = (point(r, body, side + j) for j in ("Hip", "Knee", "Ankle"))
                a, b = sub(hip, knee), sub(ankle, knee)
                cos = dot(a, b) / (norm(a) * norm(b))
                flexion.append(180.0 - math.degrees(math.acos(max(-1.0, min(1.0, cos)))))
                lengths.append(norm(a) + norm(b))
        print(f"  {'captured' if body == 'cap' else 'solved  '} knee flexion median "
              f"{statistics.median(flexion):.0f} deg, thigh + shank {100 * statistics.fmean(lengths):.1f} cm",
              file=out)
    # Hands against feet, along the HMD heading.
    hands, cap_feet, sol_feet = [], [], []
    for r in rows:
        q = tuple(float(r[f"hmd_{k}"]) for k in ("qw", "qx", "qy", "qz"))
        heading = unit_flat(rotate(q, (0.0, 0.0, -1.0)))
        left = tuple(float(r[f"left_{a}"]) for a in "xyz")
        right = tuple(float(r[f"right_{a}"]) for a in "xyz")
        hands.append(dot(sub(left, right), heading))
        cap_feet.append(dot(sub(point(r, "cap", "leftAnkle"), point(r, "cap", "rightAnkle")),
                            heading))
        sol_feet.append(dot(sub(point(r, "sol", "leftAnkle"), point(r, "sol", "rightAnkle")),
                            heading))
    max_lag = min(int(round(0.5 / dt)), n // 3)
    best_lag, best = lag_of_best_fit(hands, cap_feet, max_lag, -1.0)
    # The solved feet's phase against the captured, after the first second (the first strides are
    # guessed): positive when the solved feet follow the captured.
    skip = min(int(round(1.0 / dt)), n // 2)
    phase_lag, phase_r = lag_of_best_fit(cap_feet[skip:], sol_feet[skip:],
                                         min(max_lag, (n - skip) // 3), 1.0)
    print(f"  hands vs captured feet r = {correlation(hands, cap_feet):+.2f} "
          f"(best -r {best:.2f} with the feet {1000 * best_lag * dt:.0f} ms behind); "
          f"solved vs captured feet r = {correlation(sol_feet, cap_feet):+.2f} "
          f"(after 1 s best r {phase_r:.2f} with the solved feet {1000 * phase_lag * dt:.0f} ms "
          f"behind)", file=out)
    # Jitter per joint, solved over captured.
    ratios = []
    for joint in JITTER_JOINTS:
        cap = mean_jerk([point(r, "cap", joint) for r in rows], dt)
        sol = mean_jerk([point(r, "sol", joint) for r in rows], dt)
        ratios.append(f"{joint} {sol / cap:.1f}x" if cap > 0 else f"{joint} -")
    print("  jitter solved / captured: " + ", ".join(ratios), file=out)
    # How low the pelvis goes, and how little the head stays above it.
    for body in ("cap", "sol"):
        lowest = min(point(r, body, "pelvis")[1] for r in rows)
        above = min(point(r, body, "head")[1] - point(r, body, "pelvis")[1] for r in rows)
        print(f"  {'captured' if body == 'cap' else 'solved  '} pelvis lowest {lowest:.2f} m, "
              f"head above the pelvis at least {above:.2f} m", file=out)
    # Knee jerk.
    for body in ("cap", "sol"):
        knee = [j for joint in ("leftKnee", "rightKnee")
                for j in jerks([point(r, body, joint) for r in rows], dt)]
        print(f"  {'captured' if body == 'cap' else 'solved  '} knee jerk p99 "
              f"{percentile(knee, 0.99):.0f} m/s^3", file=out)
    figures = what_ifs(rows)
    print("  lower body cm: " + "; ".join(f"{label} {value:.1f}"
                                         for label, value in zip(WHAT_IF_LABELS, figures)),
          file=out)
    return figures


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dump", help="a CSV written by embody-eval --dump")
    ap.add_argument("--clip", default="", help="only the clips whose name starts with this")
    args = ap.parse_args()
    try:
        clips = read_dump(args.dump)
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"dump_report.py: cannot read {args.dump}: {e}")
    chosen = [c for c in clips if c.startswith(args.clip)]
    if not chosen:
        sys.exit(f"dump_report.py: no clip in {args.dump} starts with {args.clip!r}")
    results = [report(name, clips[name], sys.stdout) for name in chosen]
    results = [r for r in results if r is not None]
    if len(results) > 1:
        means = [statistics.fmean(r[k] for r in results) for k in range(len(WHAT_IF_LABELS))]
        print(f"mean over {len(results)} clips, lower body cm: " +
              "; ".join(f"{label} {value:.1f}" for label, value in zip(WHAT_IF_LABELS, means)))


if __name__ == "__main__":
    main()
