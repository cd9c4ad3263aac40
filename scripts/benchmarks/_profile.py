"""The profile table per system: where a benchmark's wall time goes, from py-spy samples.

:func:`profile_target` runs one benchmark function (``SECTION:FUNCTION``, see
:mod:`benchmarks._child`) in a tree under ``py-spy record --native`` (raw format, into
``OUT_DIR``) and returns its numbers and the share of samples per :func:`category`.
:func:`category` names what a sampled stack is doing: the innermost frame it recognises wins,
so a render that a range scanner asks for counts as ``render (VTK)`` and the wheel-drive output
the plant's step reads counts as ``systems/wheel_drive``. Python frames of the project count by
module (``systems/mission_monitor``, ``systems/executive``, ``maxq``, ...); Drake's C++ by what
it is (the SAP contact solve, the rest of the plant's step, geometry queries, the Simulator).

py-spy must be installed (``pip install py-spy``); :func:`have_py_spy` says whether it is.
"""

from __future__ import annotations

import collections
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from ._child import MARKER

CHILD = Path(__file__).resolve().parent / "_child.py"
# Drake C++ symbols -> category, tried in order on each native frame (innermost first).
NATIVE_CATEGORIES = (
    (("RenderDepthImage", "RenderLabelImage", "RenderColorImage", "RenderEngine", "vtk"),
     "render (VTK)"),
    (("contact_solvers", "SapSolver", "Sap"), "plant: SAP contact solve"),
    (("geometry::internal::ProximityEngine", "fcl::", "drake::geometry"),
     "plant: geometry queries"),
    (("drake::multibody",), "plant: rest of the step"),
    (("drake::systems::Simulator", "drake::systems::"), "Simulator / framework"),
)
SIMULATING = "drake::systems::Simulator<double>::"  # AdvanceTo, Initialize
OUTSIDE = "outside the simulation (imports, building the diagram, results)"
PROJECT_PACKAGES = ("systems", "diagrams", "maxq", "worlds", "models", "fileio")


def have_py_spy() -> bool:
    """Whether ``py-spy`` is on the PATH or beside this Python."""
    return _py_spy() is not None


def _py_spy() -> str | None:
    beside = Path(sys.executable).with_name("py-spy")
    return str(beside) if beside.exists() else shutil.which("py-spy")


def _python_category(frame: str) -> str | None:
    """``"name (path:line)"`` of a project module -> ``package/module`` (``systems/executive``
    for the executive's package); None for other Python."""
    if not frame.endswith(")") or " (" not in frame:
        return None
    path = frame.rsplit(" (", 1)[1].rsplit(":", 1)[0]
    parts = Path(path).parts  # relative to the tree's root (py-spy shortens them)
    if len(parts) < 2 or parts[0] not in PROJECT_PACKAGES:
        return None
    if parts[0] == "maxq":
        return "maxq (learner)"
    return f"{parts[0]}/{parts[1] if len(parts) > 2 else Path(parts[1]).stem}"


def category(stack: list[str]) -> str:
    """What the innermost recognised frame of ``stack`` (outermost first) is doing; a stack
    outside the Simulator's ``Initialize`` / ``AdvanceTo`` is :data:`OUTSIDE`."""
    if not any(SIMULATING in frame for frame in stack):
        return OUTSIDE
    for frame in reversed(stack):
        python = _python_category(frame)
        if python is not None:
            return python
        if ".py:" in frame:
            continue
        for needles, name in NATIVE_CATEGORIES:
            if any(n in frame for n in needles):
                return name
    return "other (Python interpreter, libraries)"


def shares(raw_text: str) -> dict[str, float]:
    """py-spy's raw output (``frame;frame;... count`` lines) -> {category: share of samples},
    largest first."""
    counts: collections.Counter = collections.Counter()
    for line in raw_text.splitlines():
        stack, _, count = line.rpartition(" ")
        if stack and count.isdigit():
            counts[category(stack.split(";"))] += int(count)
    total = sum(counts.values()) or 1
    return {k: v / total for k, v in counts.most_common()}


def profile_target(tree: Path, target: str, out_dir: Path, *, rate: int = 20) -> tuple[dict, dict]:
    """Runs ``target`` (``SECTION:FUNCTION``) with ``tree``'s packages under py-spy; returns
    (its numbers, :func:`shares` of the samples). Writes ``OUT_DIR/profile_<name>.txt``."""
    raw = out_dir / f"profile_{tree.name}_{target.replace(':', '_')}.txt"
    env = dict(os.environ, PYTHONPATH=str(tree))
    done = subprocess.run(
        [_py_spy(), "record", "--native", "-r", str(rate), "-f", "raw", "-o", str(raw), "--",
         sys.executable, str(CHILD), target, str(out_dir)],
        cwd=tree, env=env, capture_output=True, text=True, check=True)
    return child_numbers(done.stdout), shares(raw.read_text())


def child_numbers(stdout: str) -> dict:
    """The numbers a :mod:`benchmarks._child` printed."""
    for line in reversed(stdout.splitlines()):
        if line.startswith(MARKER):
            return json.loads(line[len(MARKER):])
    raise RuntimeError(f"no benchmark numbers in the child's output:\n{stdout[-2000:]}")


def run_child(tree: Path, target: str, out_dir: Path) -> dict:
    """The numbers of ``target`` run in a process of its own with ``tree``'s packages."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    done = subprocess.run([sys.executable, str(CHILD), target, str(out_dir)], cwd=tree, env=env,
                          capture_output=True, text=True)
    if done.returncode:
        raise RuntimeError(f"{target} in {tree} failed:\n{done.stderr[-3000:]}")
    return child_numbers(done.stdout)


__all__ = ["category", "child_numbers", "have_py_spy", "profile_target", "run_child", "shares"]
