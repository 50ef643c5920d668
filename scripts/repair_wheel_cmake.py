"""Rewrite the build machine's Python paths that the ROS wheels bake into their CMake files.

The ros-jazzy-* wheels are built under /opt/python/cp311-cp311; their exported *.cmake files
name that interpreter's include directory and numpy's, which do not exist here. rosidl's
Python generator needs the real ones, so setup runs this once per venv (idempotent).
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

BAKED = re.compile(r"/opt/python/cp3\d+-cp3\d+")


def replacements() -> list[tuple[str, str]]:
    include = sysconfig.get_paths()["include"]
    ver = f"python{sys.version_info.major}.{sys.version_info.minor}"
    numpy_inc = numpy.get_include()
    return [
        (f"/opt/python/cp311-cp311/lib/{ver}/site-packages/numpy/_core/include", numpy_inc),
        (f"/opt/python/cp311-cp311/include/{ver}", include),
    ]


def repair(prefix: Path) -> int:
    changed = 0
    pairs = replacements()
    for path in sorted((prefix / "share").rglob("*.cmake")):
        text = path.read_text(errors="surrogateescape")
        if not BAKED.search(text):
            continue
        new = text
        for old, good in pairs:
            new = new.replace(old, good)
        if new != text:
            path.write_text(new, errors="surrogateescape")
            changed += 1
        left = BAKED.search(new)
        if left:
            print(f"warning: {path} still names {left.group(0)}", file=sys.stderr)
    return changed


if __name__ == "__main__":
    n = repair(Path(sys.prefix))
    print(f"repaired {n} CMake files under {sys.prefix}/share")
