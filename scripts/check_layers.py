#!/usr/bin/env python3
"""Fail when a forbidden include edge appears, so docs/architecture.md stays true.

Usage: check_layers.py ROOT      check the tree at ROOT
       check_layers.py --self-test  prove the checker catches a forbidden edge and passes a clean tree
"""
import pathlib
import re
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.MULTILINE)

# (folder, forbidden include patterns, why). A file is checked by every rule whose folder contains it.
RULES = [
    ("core", [r"^boost/", r"^nlohmann/", r"^embody/(proto|server|client)/", r"^hidapi", r"^openssl/",
              r"^(iostream|fstream|thread|mutex|cstdio)$"],
     "core knows GLM and the standard library only: no I/O, Boost, JSON or threads"),
    ("proto", [r"^embody/(core|server|client)/", r"^glm/", r"^boost/", r"^openssl/"],
     "proto knows bytes and JSON, never core, GLM or Boost"),
    ("server/sim", [r"^boost/", r"^openssl/", r"^embody/server/net/", r"^net/"],
     "the simulation compiles without Boost; only server/net includes Beast"),
    ("clients", [r"^embody/(core|server)/"],
     "clients talk to the server through proto only"),
]
SOURCE_SUFFIXES = {".h", ".hpp", ".cpp", ".cc"}


def violations(root: pathlib.Path):
    found = []
    for folder, patterns, why in RULES:
        base = root / folder
        if not base.is_dir():
            continue
        for path in sorted(base.rglob("*")):
            if path.suffix not in SOURCE_SUFFIXES or "node_modules" in path.parts:
                continue
            text = path.read_text(encoding="utf-8", errors="replace")
            for match in INCLUDE.finditer(text):
                header = match.group(1)
                if any(re.search(p, header) for p in patterns):
                    line = text.count("\n", 0, match.start()) + 1
                    found.append(f"{path.relative_to(root)}:{line}: includes <{header}>: {why}")
    return found


def self_test() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        (root / "core/src").mkdir(parents=True)
        clean = root / "core/src/ok.cpp"
        clean.write_text('#include <glm/glm.hpp>\n#include <vector>\n#include "embody/core/skeleton.h"\n')
        if violations(root):
            print("self-test: a clean tree was reported as violating", file=sys.stderr)
            return 1
        (root / "server/sim").mkdir(parents=True)
        (root / "server/sim/bad.cpp").write_text("#include <boost/beast.hpp>\n")
        (root / "core/src/bad.cpp").write_text("#include <nlohmann/json.hpp>\n")
        found = violations(root)
        if len(found) != 2:
            print(f"self-test: expected 2 violations, got {found}", file=sys.stderr)
            return 1
    print("self-test: forbidden edges are caught, clean trees pass")
    return 0


def main(argv) -> int:
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    found = violations(pathlib.Path(argv[1]))
    for v in found:
        print(v, file=sys.stderr)
    if found:
        print(f"{len(found)} forbidden include edge(s); see docs/architecture.md", file=sys.stderr)
        return 1
    print("include edges: all allowed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
