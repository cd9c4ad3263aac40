"""Runs one benchmark section (or one of its functions) in this process and prints its numbers
as JSON on the last line of stdout, after :data:`MARKER`: how ``scripts/benchmark.py`` measures
a tree in a process of its own (``--baseline``: the same section code against another
checkout's packages, which ``PYTHONPATH`` names; ``--profile``: under py-spy).

Usage (from the root of the tree to measure, with ``PYTHONPATH`` = that root)::

    python /path/to/scripts/benchmarks/_child.py SECTION[:FUNCTION] OUT_DIR

``FUNCTION`` (default ``run``) is called with the output folder and returns a dict of numbers.
Writes nothing itself (the section may write under OUT_DIR).
"""

import importlib
import json
import sys
from pathlib import Path

MARKER = "BENCHMARK-JSON "


def main(argv: list[str]) -> int:
    target, out_dir = argv
    section, _, function = target.partition(":")
    # scripts/ (for benchmarks.<name>) instead of this folder, whose maxq.py would hide the
    # maxq package
    sys.path[0] = str(Path(__file__).resolve().parent.parent)
    module = importlib.import_module(f"benchmarks.{section}")
    numbers = getattr(module, function or "run")(Path(out_dir))
    print(MARKER + json.dumps(numbers), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
