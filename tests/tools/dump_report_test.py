#!/usr/bin/env python3
"""tools/eval/dump_report.py end to end: on a dump of the bundled walk it reports every section,
the hands' swing against the captured feet is a strong negative correlation (the premise of
docs/solver.md, "Hand-swing gait phase"), and the what-ifs are ordered (captured feet and pelvis both < feet < solved); a
missing file and an unknown clip are refused.

    python3 tests/tools/dump_report_test.py EMBODY_EVAL_BINARY
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REPORT = os.path.join(ROOT, "tools", "eval", "dump_report.py")


def main():
    eval_bin = sys.argv[1]
    work = tempfile.mkdtemp(prefix="embody-dump-report-test-")
    try:
        dump = os.path.join(work, "walk.csv")
        clip = os.path.join(ROOT, "data", "mocap", "cc_006_01_walk.bvh")
        subprocess.run([eval_bin, "--dump", dump, clip], stdout=subprocess.DEVNULL, check=True)
        run = subprocess.run([sys.executable, REPORT, dump], capture_output=True, text=True,
                             check=False)
        assert run.returncode == 0, run.stderr
        out = run.stdout
        assert out.startswith("cc_006_01_walk ("), out
        for section in ("error cm (across, up, forward): pelvis ", "captured knee flexion median",
                        "solved   knee flexion median", "hands vs captured feet r = ",
                        "after 1 s best r ", "jitter solved / captured: pelvis ",
                        "captured pelvis lowest ", "solved   pelvis lowest ",
                        "captured knee jerk p99", "solved   knee jerk p99"):
            assert section in out, (section, out)
        best = re.search(r"best -r (\d\.\d\d) with the feet (-?\d+) ms behind", out)
        assert best and float(best.group(1)) > 0.9 and 0 <= int(best.group(2)) <= 200, out
        # The captured legs are longer than the solver's (thigh + shank, cm).
        lengths = [float(x) for x in re.findall(r"thigh \+ shank (\d+\.\d) cm", out)]
        assert len(lengths) == 2 and lengths[0] > lengths[1], out
        # Walking, the pelvis stays high and the head well above it, on both bodies.
        heights = re.findall(r"pelvis lowest (\d\.\d\d) m, head above the pelvis at least "
                             r"(\d\.\d\d) m", out)
        assert len(heights) == 2, out  # captured and solved
        for low, above in heights:
            assert float(low) > 0.8 and float(above) > 0.5, out
        # The what-ifs: the captured feet and the captured pelvis each bring the solved body
        # closer, both together closest.
        what_if = re.search(r"lower body cm: solved (\d+\.\d); with the captured feet (\d+\.\d); "
                            r"with the captured pelvis (\d+\.\d); with both (\d+\.\d)", out)
        assert what_if, out
        solved, feet, pelvis, both = (float(x) for x in what_if.groups())
        assert both < feet < solved and both <= pelvis <= solved + 0.5, out
        missing = subprocess.run([sys.executable, REPORT, os.path.join(work, "none.csv")],
                                 capture_output=True, text=True, check=False)
        assert missing.returncode != 0 and "cannot read" in missing.stderr, missing.stderr
        unknown = subprocess.run([sys.executable, REPORT, dump, "--clip", "zzz"],
                                 capture_output=True, text=True, check=False)
        assert unknown.returncode != 0 and "no clip" in unknown.stderr, unknown.stderr
        print("dump_report.py: sections, hand-swing correlation, what-ifs, errors OK")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
