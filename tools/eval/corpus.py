"""The evaluation corpus: data/mocap/manifest.csv read into rows, and leave-one-subject-out folds.

A fold holds out every clip of one subject and trains on the clips of all the others. Clips of one
subject share a body, a recording day and a style, so the split is by subject, never by clip.
"""

import csv
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEFAULT_MANIFEST = os.path.join(ROOT, "data", "mocap", "manifest.csv")
COLUMNS = ("file", "subject", "category", "description", "in_embody_fit")


def read_manifest(path=DEFAULT_MANIFEST):
    """Rows of the manifest as dicts; "path" is the clip's file, resolved beside the manifest.
    Raises ValueError naming the file for a missing column, an unknown in_embody_fit value or a
    clip listed twice."""
    folder = os.path.dirname(os.path.abspath(path))
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f"{path}: missing column(s) {', '.join(missing)}")
        rows = []
        seen = set()
        for line, row in enumerate(reader, start=2):
            if row["in_embody_fit"] not in ("yes", "no"):
                raise ValueError(f"{path}:{line}: in_embody_fit must be yes or no")
            if row["file"] in seen:
                raise ValueError(f"{path}:{line}: {row['file']} is listed twice")
            seen.add(row["file"])
            row = dict(row)
            row["path"] = os.path.join(folder, row["file"])
            row["name"] = os.path.splitext(os.path.basename(row["file"]))[0]
            rows.append(row)
    return rows


def subjects(rows):
    """The subjects in the rows, sorted."""
    return sorted({r["subject"] for r in rows})


def embody_fit_subjects(rows):
    """Subjects with at least one clip the embody preset was fitted to."""
    return sorted({r["subject"] for r in rows if r["in_embody_fit"] == "yes"})


def loso_folds(rows):
    """[(held-out subject, training rows, held-out rows)], one fold per subject, in subject order.
    No held-out subject's clip is ever a training clip."""
    folds = []
    for subject in subjects(rows):
        train = [r for r in rows if r["subject"] != subject]
        test = [r for r in rows if r["subject"] == subject]
        folds.append((subject, train, test))
    return folds
