#!/usr/bin/env python3
"""tools/eval/tune.py end to end: a three-iteration search on two clips writes a parameter file
that embody-eval accepts and prints every in-sample score with a held-out one beside it (by default
the manifest's clips of the subjects not searched on), --freeze keeps a field where it started,
--sensitivity moves each field by a share of its value, and bad options are refused.

    python3 tests/tools/tune_test.py EMBODY_EVAL_BINARY
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TUNE = os.path.join(ROOT, "tools", "eval", "tune.py")


def main():
    eval_bin = sys.argv[1]
    work = tempfile.mkdtemp(prefix="embody-tune-test-")
    try:
        clips = os.path.join(work, "clips")
        os.mkdir(clips)
        for name in ("cc_006_01_walk.bvh", "cc_002_10_standing_wash_self_excerpt.bvh"):
            shutil.copy(os.path.join(ROOT, "data", "mocap", name), clips)
        start = os.path.join(work, "start.json")
        with open(start, "w") as f:
            json.dump({"stance_width_m": 0.3}, f)
        out = os.path.join(work, "best.json")
        run = subprocess.run(
            [sys.executable, TUNE, "--eval", eval_bin, "--clips", clips, "--start", start,
             "--iterations", "3", "--rates", "60", "--min-wins", "0", "--freeze",
             "stance_width_m", "--out", out], capture_output=True, text=True, check=False)
        assert run.returncode == 0, run.stderr
        # Searched on subjects 002 and 006: the other three subjects' 33 clips are held out.
        assert run.stdout.startswith("held out: 33 manifest clips of the subjects not searched "
                                     "on (searched: 002, 006)"), run.stdout
        scored = [line for line in run.stdout.splitlines()
                  if line.startswith(("start: ", "best: ", "["))]
        assert scored and all(" | held-out " in line for line in scored), run.stdout
        assert "best: train " in run.stdout and "wrote " + out in run.stdout, run.stdout
        with open(out) as f:
            best = json.load(f)
        assert best["stance_width_m"] == 0.3, best  # frozen
        # The file is a valid --params file for embody-eval.
        printed = subprocess.run([eval_bin, "--params", out, "--print-params"],
                                 capture_output=True, text=True, check=True)
        effective = json.loads(printed.stdout)
        for name, value in best.items():
            assert abs(effective[name] - value) < 1e-6, (name, effective[name], value)
        bad = subprocess.run(
            [sys.executable, TUNE, "--eval", eval_bin, "--clips", clips, "--freeze",
             "not_a_field", "--iterations", "1", "--out", out], capture_output=True, text=True,
            check=False)
        assert bad.returncode != 0 and "not_a_field" in bad.stderr, bad.stderr
        empty = os.path.join(work, "empty")
        os.mkdir(empty)
        none = subprocess.run([sys.executable, TUNE, "--eval", eval_bin, "--clips", empty,
                               "--out", out], capture_output=True, text=True, check=False)
        assert none.returncode != 0 and "no .bvh clips" in none.stderr, none.stderr
        held = os.path.join(work, "held")
        os.mkdir(held)
        shutil.copy(os.path.join(ROOT, "data", "mocap", "corpus", "cc_005_03.bvh"), held)
        sens = subprocess.run(
            [sys.executable, TUNE, "--eval", eval_bin, "--clips", clips, "--heldout", held,
             "--start", start, "--rates", "60", "--min-wins", "0", "--sensitivity", "0.05"],
            capture_output=True, text=True, check=False)
        assert sens.returncode == 0, sens.stderr
        assert "held out: 1 clips in " + held in sens.stdout, sens.stdout
        assert "stance_width_m 0.315: score" in sens.stdout, sens.stdout  # 0.3 moved by +5 %
        moves = [line for line in sens.stdout.splitlines() if ": score " in line]
        assert moves and all(" | held-out " in line for line in moves), sens.stdout
        assert "stance_width_m 0.285: score" in sens.stdout, sens.stdout
        assert "sensitivity 0.05: " in sens.stdout and " moves, median |change| " in sens.stdout, \
            sens.stdout
        no_out = subprocess.run([sys.executable, TUNE, "--eval", eval_bin, "--clips", clips],
                                capture_output=True, text=True, check=False)
        assert no_out.returncode != 0 and "--out is needed" in no_out.stderr, no_out.stderr
        print("tune.py: search, held-out scores, --freeze, --sensitivity, output file and errors OK")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
