#!/usr/bin/env python3
"""The leave-one-subject-out split of tools/eval (corpus.py) and tune.py --loso: no held-out
subject's clip is ever in a fold's training set, the folds cover every manifest clip once, and
tune.py --loso searches each fold on the other subjects only and prints the held-out score beside
the training one.

    python3 tests/tools/tune_folds_test.py EMBODY_EVAL_BINARY
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools", "eval"))
import corpus  # noqa: E402

TUNE = os.path.join(ROOT, "tools", "eval", "tune.py")


def check_real_manifest():
    rows = corpus.read_manifest()
    assert len(rows) == 53, len(rows)
    assert corpus.subjects(rows) == ["002", "005", "006", "007", "131"], corpus.subjects(rows)
    assert corpus.embody_fit_subjects(rows) == ["002", "006", "007", "131"]
    assert sum(r["in_embody_fit"] == "yes" for r in rows) == 10
    for r in rows:
        assert os.path.isfile(r["path"]), r["path"]
    folds = corpus.loso_folds(rows)
    assert [f[0] for f in folds] == corpus.subjects(rows)
    held_out = []
    for subject, train, test in folds:
        assert test and all(r["subject"] == subject for r in test), subject
        assert train and all(r["subject"] != subject for r in train), subject
        assert not {r["file"] for r in train} & {r["file"] for r in test}, subject
        assert len(train) + len(test) == len(rows), subject
        held_out += [r["file"] for r in test]
    assert sorted(held_out) == sorted(r["file"] for r in rows)  # each clip held out once


def check_bad_manifest(work):
    path = os.path.join(work, "dup.csv")
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(corpus.COLUMNS)
        w.writerow(["a.bvh", "001", "walk", "walk", "no"])
        w.writerow(["a.bvh", "002", "walk", "walk", "no"])
    try:
        corpus.read_manifest(path)
    except ValueError as e:
        assert "a.bvh is listed twice" in str(e), e
    else:
        raise AssertionError("a clip listed twice was accepted")


def check_tune_loso(eval_bin, work):
    clips = {"cc_006_01_walk.bvh": "006", "cc_006_08_sidestep_dribble.bvh": "006",
             "cc_007_06_walk.bvh": "007"}
    manifest = os.path.join(work, "manifest.csv")
    with open(manifest, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(corpus.COLUMNS)
        for name, subject in clips.items():
            shutil.copy(os.path.join(ROOT, "data", "mocap", name), work)
            w.writerow([name, subject, "walk", "walk", "no"])
    out = os.path.join(work, "folds.json")
    run = subprocess.run([sys.executable, TUNE, "--eval", eval_bin, "--loso", "--manifest",
                          manifest, "--iterations", "2", "--out", out],
                         capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    text = run.stdout
    assert "fold 006: searches on 1 clips of subjects 007; holds out 2 clips of subject 006" \
        in text, text
    assert "fold 007: searches on 2 clips of subjects 006; holds out 1 clips of subject 007" \
        in text, text
    scored = [line for line in text.splitlines() if line.startswith(("start: ", "best: ", "["))]
    assert len(scored) >= 4 and all(" | held-out " in line for line in scored), text
    assert "| **mean over folds** |" in text and "tune.py: took " in text, text
    with open(out) as f:
        found = json.load(f)
    assert sorted(found) == ["006", "007"], found


def main():
    eval_bin = sys.argv[1]
    work = tempfile.mkdtemp(prefix="embody-folds-test-")
    try:
        check_real_manifest()
        check_bad_manifest(work)
        check_tune_loso(eval_bin, work)
        print("folds: no held-out subject in any training set; tune.py --loso OK")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
