"""Checks run before any work: output paths proved writable, worlds proved explorable.

A script calls these after parsing its arguments and before it simulates, trains or evaluates,
so a mistake ends the run at once (a :class:`fileio.UserError` naming the flag and the path)
instead of after an hour of simulation::

    out = writable_dir(args.out, "--out")          # created when missing, a probe file written
    html = writable_file(args.html, "--html")      # its folder created and written in
    check_outputs(args)                            # every one of --out, --report, --html given
    unreachable = check_explorable(spec, allow=args.allow_unreachable)
    spec, unreachable = check_scenario_world(scenario)    # its world, starts, explorability
    check_policy(args.policy, "maxq", "--policy")         # the file loads (then is loaded again)

:func:`writable_dir` creates the folder (as the script would) and writes and removes one hidden
probe file in it; :func:`writable_file` does the same for the file's folder. Nothing else is
written. The other checks read the spec or the policy file only.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from diagrams.rescue import resolve_world
from fileio import UserError
from maxq.domains.usar.experiments import load_policy
from worlds.reachability import unexplorable_cells
from worlds.spec import WorldSpec, load_world_spec

ALLOW_UNREACHABLE = "--allow-unreachable"


def _why(error: OSError) -> str:
    return error.strerror or str(error)


def writable_dir(path: str | os.PathLike, flag: str) -> Path:
    """``path`` as a Path, once it is a folder this process can write in (created with its
    parents when missing). UserError naming ``flag`` and ``path`` when it is a file, lies under
    a file, or cannot be created or written."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserError(flag, f"{path} is a file; expected a folder (or a path to create one)")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise UserError(flag, f"cannot create the folder {path}: a part of the path is a "
                              "file") from None
    except OSError as e:
        raise UserError(flag, f"cannot create the folder {path} ({_why(e)})") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-probe-", dir=path)
    except OSError as e:
        raise UserError(flag, f"cannot write in the folder {path} ({_why(e)})") from None
    os.close(fd)
    os.remove(probe)
    return path


def writable_file(path: str | os.PathLike, flag: str) -> Path:
    """``path`` as a Path, once its folder is writable (see :func:`writable_dir`) and ``path``
    itself is not a folder. UserError naming ``flag`` otherwise."""
    path = Path(path)
    if path.is_dir():
        raise UserError(flag, f"{path} is a folder; expected a file name")
    if path.parent.exists() and not path.parent.is_dir():
        raise UserError(flag, f"cannot write {path}: {path.parent} is a file, not a folder")
    writable_dir(path.parent, flag)
    return path


# Output options of the scripts: attribute of the parsed arguments -> (flag, is a folder).
OUTPUT_OPTIONS = {"out": ("--out", True), "report": ("--report", False), "html": ("--html", False)}


def check_outputs(args) -> None:
    """Proves every output option of parsed ``args`` that is set (``--out`` a folder,
    ``--report`` and ``--html`` files; :data:`OUTPUT_OPTIONS`) writable."""
    for name, (flag, folder) in OUTPUT_OPTIONS.items():
        value = getattr(args, name, None)
        if value is not None:
            (writable_dir if folder else writable_file)(value, flag)


def check_explorable(spec: WorldSpec, *, allow: bool, flag: str = ALLOW_UNREACHABLE) -> int:
    """The number of cells of ``spec`` no robot can reach or see from robot 1's start
    (:func:`worlds.reachability.unexplorable_cells`). When there are some and ``allow`` is
    false, a UserError naming the spec file, the first cells and ``flag``."""
    bad = unexplorable_cells(spec)
    if bad and not allow:
        shown = ", ".join(f"(row {r}, col {c})" for r, c in bad[:5])
        more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
        raise UserError(spec.source, f"{len(bad)} cell(s) of world {spec.name!r} can be neither "
                                     f"reached nor seen from robot 1's start: {shown}{more}; "
                                     f"open a way to them, or pass {flag} to run anyway")
    return len(bad)


def check_scenario_world(scenario) -> tuple[WorldSpec, int]:
    """The world spec of a :class:`~diagrams.scenario.Scenario` and its number of unexplorable
    cells, once the spec loads, has a start for every robot of the scenario, and is explorable
    (or ``scenario.allow_unreachable``); a UserError otherwise."""
    spec = load_world_spec(resolve_world(scenario.world))
    missing = [r.number for r in scenario.robots if r.number not in spec.starts]
    if missing:
        raise UserError(spec.source, f"world {spec.name!r} has start cells for robots "
                                     f"{sorted(spec.starts)}, not for robot(s) {missing} of the "
                                     "scenario (fewer robots, or another world)")
    return spec, check_explorable(spec, allow=scenario.allow_unreachable)


def check_worlds(names, *, robots: int = 1, flag: str = "--world", allow: bool = False) -> None:
    """Each world of ``names`` (names or spec files) loads, has at least ``robots`` start cells
    and is explorable (unless ``allow``); a UserError naming ``flag`` or the spec otherwise."""
    for name in names:
        spec = load_world_spec(resolve_world(name))
        if len(spec.starts) < robots:
            raise UserError(flag, f"world {spec.name!r} ({spec.source}) has "
                                  f"{len(spec.starts)} start cell(s); {robots} robots need "
                                  f"{robots}")
        check_explorable(spec, allow=allow)


def check_policy(path: str | os.PathLike | None, method: str, flag: str) -> None:
    """Loads the policy file ``path`` of ``method`` (``"maxq"`` or ``"flat-q"``) once to prove
    it usable (:class:`maxq.persistence.PolicyFileError` otherwise, naming the file); a missing
    path is a UserError naming ``flag``. None: nothing to check."""
    if path is None:
        return
    if not Path(path).is_file():
        raise UserError(flag, f"{path}: no such policy file (train one with "
                              "scripts/train_maxq.py)")
    load_policy(Path(path), method)


__all__ = ["ALLOW_UNREACHABLE", "OUTPUT_OPTIONS", "check_explorable", "check_outputs",
           "check_policy", "check_scenario_world", "check_worlds", "writable_dir",
           "writable_file"]
