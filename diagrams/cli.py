"""The command-line vocabulary every script in ``scripts/`` shares: one parent parser.

Each option means the same in every script that takes it:

* ``--world W [W ...]``: world names (world1..world4, a spec stem in ``worlds/``) or world-spec
  files; a script that runs one world takes exactly one.
* ``--seeds S [S ...]``: a list of seeds; each item a number or an inclusive range ``A-B``
  (``--seeds 0-7`` is seeds 0 to 7, ``--seeds 0 3 5-6`` is 0, 3, 5, 6). ``--seed N`` is one seed.
* ``--robots K`` (``K [K ...]`` where a script compares team sizes): team sizes 1..9.
* ``--mode M`` (``M [M ...]`` where a script compares modes): ``autonomous`` or
  ``semi-autonomous``.
* ``--out DIR``: the output directory (created when missing).
* ``--quiet``: no progress bars. ``--jobs N``: missions run at a time (processes).
* ``--allow-unreachable``: run a world with cells no robot can reach or see (an error
  otherwise; the metrics then count them).
* ``--debug`` (every script): a user error shows its Python traceback (as does the environment
  variable ``USAR_DEBUG=1``).
* The batch flags (``batch=True``, :mod:`diagrams.mission_batch`): ``--backend local|ray``
  (processes here, or one Ray task per mission), ``--ray-address ADDR`` (a running Ray cluster;
  without it ``--backend ray`` starts a local one of ``--jobs`` CPUs), ``--timeout S`` (wall
  seconds a mission may take before it is recorded as failed), ``--shard K/N`` (run only part K
  of N of the missions), ``--resume`` (reuse the missions the batch state file records as done;
  run the failed and missing ones).

Use::

    parser = make_parser(__doc__, parents=[common(out=None, seeds=[0], jobs=2)])
    parser.add_argument("--policy", type=Path, default=DEFAULT_POLICY, help="policy file")
    args = parser.parse_args(argv)

:func:`make_parser` shows every default in ``--help``; a bad value is an argparse error naming
the flag (``argument --seeds: ...``). A ``--world`` is parsed while the arguments are (a bad
spec is an error naming ``--world`` and the spec's ``file:line:column``).

Every script's ``main`` is wrapped in :func:`user_errors`: a :class:`fileio.UserError` raised
anywhere in it prints ``error: <file or flag>: <what was expected>`` on stderr and returns
exit status 2, with no traceback::

    @user_errors
    def main(argv=None) -> int:
        ...

Reads the world specs named by ``--world``; writes nothing.
"""

import argparse
import functools
import math
import os
import re
import sys
from pathlib import Path

from diagrams.batch_state import Shard
from diagrams.rescue import resolve_world
from fileio import UserError
from fileio.errors import EXIT_USER_ERROR
from worlds.spec import load_world_spec

MODES = ("autonomous", "semi-autonomous")
REQUIRED = object()  # a default meaning "the option must be given"
_OMIT = object()


def seed_items(text: str) -> list[int]:
    """The seeds of one ``--seeds`` item: ``"3"`` -> [3], ``"0-7"`` -> [0, ..., 7]."""
    first, sep, last = text.partition("-")
    try:
        low = int(first)
        high = int(last) if sep else low
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a seed or a seed range (expected N or A-B, e.g. 3 or 0-7)")
    if low < 0 or high < low:
        raise argparse.ArgumentTypeError(
            f"{text!r}: a seed range A-B needs 0 <= A <= B (e.g. 0-7)")
    return list(range(low, high + 1))


class _SeedList(argparse.Action):
    """Flattens the items of ``--seeds`` (each a list of :func:`seed_items`) into one list."""

    def __call__(self, parser, namespace, values, option_string=None):
        seeds = [s for item in values for s in item]
        if len(set(seeds)) != len(seeds):
            parser.error(f"argument {option_string}: a seed is given twice: {seeds}")
        setattr(namespace, self.dest, seeds)


DEBUG_FLAG, DEBUG_ENV = "--debug", "USAR_DEBUG"


def debugging(argv=None) -> bool:
    """True when user errors should show their traceback: ``--debug`` in ``argv`` (default
    ``sys.argv``) or the environment variable ``USAR_DEBUG`` set to anything but ``""``/``0``."""
    args = sys.argv[1:] if argv is None else list(argv)
    return DEBUG_FLAG in args or os.environ.get(DEBUG_ENV, "") not in ("", "0")


def user_errors(main):
    """Wraps a script's ``main(argv=None)``: a :class:`fileio.UserError` prints
    ``error: <where>: <message>`` on stderr and returns :data:`fileio.errors.EXIT_USER_ERROR`
    (2), without a traceback, unless :func:`debugging` (then it is raised as is)."""

    @functools.wraps(main)
    def wrapper(argv=None, *args, **kwargs):
        try:
            return main(argv, *args, **kwargs)
        except UserError as e:
            if debugging(argv):
                raise
            print(f"error: {e}", file=sys.stderr)
            return EXIT_USER_ERROR

    return wrapper


def world_name(text: str) -> str:
    """A ``--world`` item, checked to name a world whose spec loads (the name is returned
    unchanged); a bad spec's error names its ``file:line:column``."""
    try:
        load_world_spec(resolve_world(text))
    except UserError as e:
        raise argparse.ArgumentTypeError(str(e).removeprefix("Scenario.world: "))
    return text


def _number(text: str, kind: type, ok, expected: str):
    """``kind(text)`` when that parses and passes ``ok``; otherwise an argparse type error."""
    try:
        value = kind(text)
    except ValueError:
        value = None
    if value is None or not ok(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not {expected}")
    return value


def team_size(text: str) -> int:
    """A ``--robots`` item: an integer 1..9."""
    return _number(text, int, lambda k: 1 <= k <= 9, "a team size (expected 1..9)")


def positive_int(text: str) -> int:
    """An integer >= 1 (``--jobs``, counts)."""
    return _number(text, int, lambda n: n >= 1, "an integer >= 1")


def positive_float(text: str) -> float:
    """A finite number > 0 (times in seconds)."""
    return _number(text, float, lambda x: math.isfinite(x) and x > 0, "a finite number > 0")


def non_negative_float(text: str) -> float:
    """A finite number >= 0 (a rate, a time where 0 means "no limit")."""
    return _number(text, float, lambda x: math.isfinite(x) and x >= 0, "a finite number >= 0")


def port_number(text: str) -> int:
    """A TCP port: an integer 0..65535 (0: any free port)."""
    return _number(text, int, lambda n: 0 <= n <= 65535, "a TCP port (expected 0..65535)")


def finite_float(text: str) -> float:
    """Any finite number (``nan`` and ``inf`` refused)."""
    return _number(text, float, math.isfinite, "a finite number")


def probability(text: str) -> float:
    """A probability: a number in 0..1."""
    return _number(text, float, lambda x: 0 <= x <= 1, "a probability (expected 0..1)")


def _add(p, flag: str, default, *, many: bool, helps: dict, **kwargs) -> None:
    if default is _OMIT:
        return
    kwargs["help"] = helps.get(flag, kwargs["help"])
    if default is REQUIRED:
        kwargs["required"] = True
    else:
        kwargs["default"] = default
    if many:
        kwargs["nargs"] = "+"
    p.add_argument(flag, **kwargs)


def common(*, world=_OMIT, worlds: bool = False, seeds=_OMIT, seed=_OMIT, robots=_OMIT,
           teams: bool = False, mode=_OMIT, modes: bool = False, mode_choices=MODES,
           out=_OMIT, quiet: bool = False, jobs=_OMIT, allow_unreachable: bool = False,
           batch: bool = False,
           helps: dict | None = None) -> argparse.ArgumentParser:
    """A parent parser (``parents=[...]``) holding the shared options a script takes: each one
    whose default is given (:data:`REQUIRED` makes it required; None is a default too).
    ``worlds`` / ``teams`` / ``modes``: ``--world`` / ``--robots`` / ``--mode`` take one or more
    values (a list) instead of one. ``quiet``: add ``--quiet``; ``allow_unreachable``: add
    ``--allow-unreachable`` (see :mod:`diagrams.preflight`); ``batch``: add the batch flags (the
    module docstring). ``helps``: flag -> the help text of that option in this script (e.g. what
    ``--seed`` seeds)."""
    helps = helps or {}
    p = argparse.ArgumentParser(add_help=False)
    _add(p, "--world", world, many=worlds, helps=helps, type=world_name, metavar="WORLD",
         help="world name (world1..world4, a spec stem in worlds/) or world-spec file"
              + ("s" if worlds else ""))
    _add(p, "--seeds", seeds, many=True, helps=helps, type=seed_items, action=_SeedList, metavar="SEED",
         help="seeds: numbers and inclusive ranges A-B (e.g. 0-7, or 0 3 5-6)")
    _add(p, "--seed", seed, many=False, helps=helps, type=int, help="the random seed")
    _add(p, "--robots", robots, many=teams, helps=helps, type=team_size, metavar="K",
         help="team size" + ("s" if teams else "") + ": robots 1..K start on the world's "
              "start cells 1..K")
    _add(p, "--mode", mode, many=modes, helps=helps, choices=mode_choices, metavar="MODE",
         help="control mode" + ("s" if modes else "") + ": " + " or ".join(mode_choices))
    _add(p, "--out", out, many=False, helps=helps, type=Path, metavar="DIR",
         help="output directory")
    if quiet:
        p.add_argument("--quiet", action="store_true", help="no progress bars")
    _add(p, "--jobs", jobs, many=False, helps=helps, type=positive_int, metavar="N",
         help="missions run at a time (processes)")
    if allow_unreachable:
        p.add_argument("--allow-unreachable", action="store_true",
                       help="run a world with cells no robot can reach or see (the metrics "
                            "count them) instead of refusing it")
    if batch:
        _batch_flags(p)
    return p


def _batch_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="where missions run: processes on this machine, or Ray tasks")
    p.add_argument("--ray-address", metavar="ADDR",
                   help="a running Ray cluster (e.g. 10.0.0.5:6379, or auto); without it "
                        "--backend ray starts a local cluster of --jobs CPUs")
    p.add_argument("--timeout", type=positive_float, metavar="S",
                   help="wall seconds a mission may run before it is recorded as failed")
    p.add_argument("--shard", type=Shard.parse, metavar="K/N",
                   help="run only part K of N of the missions (mission i when i %% N == K-1)")
    p.add_argument("--resume", action="store_true",
                   help="skip the missions the batch state file in the output folder records "
                        "as done; run the failed and missing ones")


def plain(text: str) -> str:
    """``text`` without reST roles and literals (``:func:`x``` -> x, ````x```` -> x)."""
    return re.sub(r"`+([^`]*)`+", r"\1", re.sub(r":[a-z]+:(?=`)", "", text))


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows a default only where there is one to show (not for required options, flags or
    options without a default)."""

    def _get_help_string(self, action):
        if (action.required or any(action.default is x for x in (None, False, argparse.SUPPRESS))
                or "%(default)" in (action.help or "")):
            return action.help
        return super()._get_help_string(action)


def make_parser(doc: str, *, parents=()) -> argparse.ArgumentParser:
    """A script's parser: the first line of its docstring ``doc`` (reST markup removed) as the
    description, every default shown in ``--help``, and ``--debug`` (see :func:`user_errors`).
    An option whose default is ``argparse.SUPPRESS`` (a shorthand that only overrides when
    given) shows none."""
    line = (doc or "").strip().splitlines()[0] if (doc or "").strip() else ""
    p = argparse.ArgumentParser(description=plain(line), parents=list(parents),
                                formatter_class=_HelpFormatter)
    p.add_argument(DEBUG_FLAG, action="store_true",
                   help=f"show the traceback of a user error (or set {DEBUG_ENV}=1)")
    return p


__all__ = ["MODES", "REQUIRED", "common", "debugging", "finite_float", "make_parser", "plain",
           "non_negative_float", "port_number", "positive_float", "positive_int", "probability", "seed_items", "team_size",
           "user_errors", "world_name"]
