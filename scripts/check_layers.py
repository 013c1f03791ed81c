#!/usr/bin/env python3
"""Fail when a forbidden include edge appears, so docs/architecture.md stays true.

Usage: check_layers.py ROOT      check the tree at ROOT
       check_layers.py --self-test  prove the checker catches forbidden edges and passes a clean tree
"""
import pathlib
import re
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.MULTILINE)

# (folder, forbidden include patterns, why, subfolders the rule skips). A file is checked by every
# rule whose folder contains it, unless it lies in one of that rule's skipped subfolders.
RULES = [
    ("core", [r"^boost/", r"^nlohmann/", r"^embody/(proto|server|client|mocap)/", r"^hidapi",
              r"^openssl/", r"^(iostream|fstream|filesystem|thread|mutex|cstdio)$"],
     "core knows GLM and the standard library only: no I/O, Boost, JSON or threads",
     ("core/mocap", "core/motion_db")),
    ("core/mocap", [r"^boost/", r"^nlohmann/", r"^embody/(core|proto|server|client)/", r"^hidapi",
                    r"^openssl/", r"^(iostream|thread|mutex|cstdio)$"],
     "core/mocap knows GLM and the standard library (file and folder reading included): never the "
     "solver, Boost, JSON or threads", ()),
    ("core/motion_db", [r"^boost/", r"^nlohmann/", r"^embody/(proto|server|client)/", r"^hidapi",
                        r"^openssl/", r"^(iostream|thread|mutex|cstdio)$"],
     "core/motion_db knows core, core/mocap, GLM and the standard library: never Boost, JSON or "
     "threads", ()),
    ("proto", [r"^embody/(core|mocap|server|client)/", r"^glm/", r"^boost/", r"^openssl/"],
     "proto knows bytes and JSON, never core, GLM or Boost", ()),
    ("server/sim", [r"^boost/", r"^openssl/", r"^embody/server/net/", r"^net/"],
     "the simulation compiles without Boost; only server/net includes Beast", ()),
    ("clients", [r"^embody/(core|server)/"],
     "clients talk to the server through proto only (embody/mocap reads clips; it is not the solver)",
     ()),
]
PRODUCT = ("core", "proto", "server", "clients")
SOURCE_SUFFIXES = {".h", ".hpp", ".cpp", ".cc"}


def product_rules(root: pathlib.Path):
    """The product never includes tools/: neither a tool's public headers nor a path into tools/."""
    tool_headers = sorted({d.name for d in root.glob("tools/*/include/embody/*") if d.is_dir()})
    patterns = [r"(^|/)tools/"] + [rf"^embody/{re.escape(name)}/" for name in tool_headers]
    why = "the product (core, proto, server, clients) never depends on tools/"
    return [(folder, patterns, why, ()) for folder in PRODUCT]


def sources(base: pathlib.Path, skipped):
    for path in sorted(base.rglob("*")):
        if path.suffix not in SOURCE_SUFFIXES or "node_modules" in path.parts:
            continue
        if any(path.is_relative_to(s) for s in skipped):
            continue
        yield path


def violations(root: pathlib.Path):
    found = []
    for folder, patterns, why, skip in RULES + product_rules(root):
        base = root / folder
        if not base.is_dir():
            continue
        for path in sources(base, [root / s for s in skip]):
            text = path.read_text(encoding="utf-8", errors="replace")
            for match in INCLUDE.finditer(text):
                header = match.group(1)
                if any(re.search(p, header) for p in patterns):
                    line = text.count("\n", 0, match.start()) + 1
                    found.append(f"{path.relative_to(root)}:{line}: includes <{header}>: {why}")
    return found


def plant(root: pathlib.Path, files):
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


CLEAN_TREE = {
    "core/src/ok.cpp": '#include <glm/glm.hpp>\n#include <vector>\n#include "embody/core/skeleton.h"\n',
    "core/mocap/src/ok.cpp": ('#include "embody/mocap/bvh.h"\n#include <filesystem>\n'
                              '#include <fstream>\n#include <sstream>\n#include <glm/glm.hpp>\n'),
    "clients/replay/src/ok.cpp": ('#include "embody/mocap/capture.h"\n'
                                  '#include "embody/proto/binary.h"\n'),
    "server/sim/ok.cpp": '#include "embody/mocap/bvh.h"\n#include "embody/core/body_solver.h"\n',
    "tools/eval/include/embody/eval/metrics.h": '#include "embody/mocap/capture.h"\n',
    "tools/eval/src/ok.cpp": ('#include "embody/eval/metrics.h"\n#include "embody/core/skeleton.h"\n'
                              '#include <nlohmann/json.hpp>\n#include <iostream>\n'),
}
# file -> the header each planted violation includes (one each).
FORBIDDEN = {
    "server/sim/bad.cpp": "boost/beast.hpp",
    "core/src/bad.cpp": "nlohmann/json.hpp",
    "core/src/io.cpp": "fstream",
    "core/src/reads_clips.cpp": "embody/mocap/bvh.h",
    "core/mocap/src/solves.cpp": "embody/core/body_solver.h",
    "core/mocap/src/json.cpp": "nlohmann/json.hpp",
    "proto/src/clips.cpp": "embody/mocap/capture.h",
    "clients/replay/src/solver.cpp": "embody/core/skeleton.h",
    "server/sim/uses_eval.cpp": "embody/eval/metrics.h",
    "clients/loadgen/src/uses_eval.cpp": "embody/eval/metrics.h",
    "core/mocap/src/uses_eval.cpp": "embody/eval/metrics.h",
    "proto/src/uses_tools_path.cpp": "../../tools/eval/include/embody/eval/metrics.h",
}


def self_test() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        plant(root, CLEAN_TREE)
        if violations(root):
            print(f"self-test: a clean tree was reported as violating: {violations(root)}",
                  file=sys.stderr)
            return 1
        plant(root, {name: f'#include "{header}"\n' for name, header in FORBIDDEN.items()})
        found = violations(root)
        expected = {f"{name}:1: includes <{header}>" for name, header in FORBIDDEN.items()}
        got = {v.split(">: ", 1)[0] + ">" for v in found}
        if got != expected or len(found) != len(FORBIDDEN):
            print(f"self-test: expected exactly {sorted(expected)}, got {found}", file=sys.stderr)
            return 1
    print(f"self-test: {len(FORBIDDEN)} planted forbidden edges are caught, a clean tree passes")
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
