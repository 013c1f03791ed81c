#!/usr/bin/env python3
"""Fails when the C# library references a type outside the .NET Standard 2.1 API.

mcs cannot compile against the netstandard.dll facade itself, so scripts/csharp compiles against
Mono's full class library and then checks the result: every type the assembly references
(ikdasm's IL listing, "[assembly]Namespace.Type") must be one that Mono's netstandard.dll 2.1
facade forwards. Types only, not members: a method added to a netstandard type by Mono alone
would pass (none of the library's calls is such a method; Unity and Godot builds would catch it).

Usage: check_netstandard.py LIBRARY.dll NETSTANDARD.dll
"""

import re
import subprocess
import sys


def il(path: str) -> str:
    return subprocess.run(["ikdasm", path], check=True, capture_output=True, text=True).stdout


def main() -> int:
    library, facade = sys.argv[1], sys.argv[2]
    allowed = set(re.findall(r"^\.class extern forwarder (\S+)", il(facade), re.M))
    if len(allowed) < 1000:
        print(f"check_netstandard: {facade} forwards only {len(allowed)} types; not the 2.1 facade?",
              file=sys.stderr)
        return 1
    used = set()
    for assembly, name in re.findall(r"\[(mscorlib|System[\w.]*|netstandard)\]([\w.`]+)", il(library)):
        used.add(name)
    outside = sorted(n for n in used if n not in allowed)
    for name in outside:
        print(f"check_netstandard: {library} uses {name}, which .NET Standard 2.1 does not have",
              file=sys.stderr)
    if not outside:
        print(f"csharp: {len(used)} framework types used by {library.rsplit('/', 1)[-1]}, "
              f"all in .NET Standard 2.1 ({len(allowed)} types)")
    return 1 if outside else 0


if __name__ == "__main__":
    sys.exit(main())
