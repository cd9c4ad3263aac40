"""The shared command line (diagrams/cli.py) and every script's parser built on it."""

import argparse
import importlib
import importlib.util
import re
import sys
from pathlib import Path

import pytest

from diagrams.cli import REQUIRED, common, make_parser, plain, seed_items

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = sorted(p for p in (REPO / "scripts").glob("*.py") if p.name != "__init__.py")
REST = re.compile(r"``|:(func|mod|class|meth|data|attr):`")


def _parse(argv, **options):
    return make_parser("A test script.", parents=[common(**options)]).parse_args(argv)


def test_seeds_are_lists_with_ranges():
    assert _parse([], seeds=[0]).seeds == [0]
    assert _parse(["--seeds", "0-7"], seeds=[0]).seeds == list(range(8))
    assert _parse(["--seeds", "0", "3", "5-6"], seeds=[0]).seeds == [0, 3, 5, 6]
    assert seed_items("4-4") == [4]


@pytest.mark.parametrize("argv, flag", [
    (["--seeds", "3-1"], "--seeds"), (["--seeds", "x"], "--seeds"),
    (["--seeds", "0-2", "1"], "--seeds"), (["--robots", "0"], "--robots"),
    (["--world", "world9"], "--world"), (["--mode", "manual"], "--mode"),
    (["--jobs", "0"], "--jobs")])
def test_a_bad_value_is_an_argparse_error_naming_the_flag(argv, flag, capsys):
    with pytest.raises(SystemExit) as e:
        _parse(argv, seeds=[0], robots=1, world="world3", mode="autonomous", jobs=2)
    assert e.value.code == 2
    assert f"argument {flag}" in capsys.readouterr().err


def test_list_forms_and_required_out(tmp_path):
    args = _parse(["--world", "world1", "world2", "--robots", "1", "3", "--mode", "autonomous",
                   "--out", str(tmp_path)], world=["world3"], worlds=True, robots=[1],
                  teams=True, mode=["autonomous"], modes=True, out=REQUIRED)
    assert (args.world, args.robots, args.mode, args.out) == (
        ["world1", "world2"], [1, 3], ["autonomous"], tmp_path)
    with pytest.raises(SystemExit):
        _parse([], out=REQUIRED)


def test_help_shows_defaults_but_not_for_required_or_flags(capsys):
    p = make_parser("Runs :func:`x` on ``y``.", parents=[common(seeds=[0, 1], seed=0, quiet=True,
                                                                  out=Path("out/x"))])
    p.print_help()
    text = capsys.readouterr().out
    assert "Runs x on y." in text and not REST.search(text)
    assert "(default: [0, 1])" in text and "(default: 0)" in text
    assert "(default: out/x)" in text and "(default: False)" not in text
    assert plain("a :class:`B` c") == "a B c"


def _parser_of(script: Path, monkeypatch):
    """The ArgumentParser ``script``'s main builds (caught at its parse_args)."""
    seen = []

    def catch(self, args=None, namespace=None):
        seen.append(self)
        raise SystemExit(0)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", catch)
    spec = importlib.util.spec_from_file_location(f"script_{script.stem}", script)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)
    spec.loader.exec_module(module)
    with pytest.raises(SystemExit):
        module.main([])
    return seen[0]


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_every_script_option_has_help_and_no_rest(script, monkeypatch, capsys):
    parser = _parser_of(script, monkeypatch)
    assert isinstance(parser.formatter_class, type) and issubclass(
        parser.formatter_class, argparse.ArgumentDefaultsHelpFormatter), script.name
    for action in parser._actions:
        assert action.help, f"{script.name}: {action.option_strings} has no help"
    text = parser.format_help()
    assert not REST.search(text), f"{script.name}: reST in --help"
    for old in ("--control-mode", "--worlds ", "--no-progress"):
        assert old not in text, f"{script.name}: {old}"


def test_console_entry_points_name_installed_callables():
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((REPO / "pyproject.toml").read_text())
    entries = project["project"]["scripts"]
    assert {"usar-run-mission", "usar-table7", "usar-experiments", "usar-evaluate",
            "usar-train-maxq", "usar-draw-diagram", "usar-teleop", "usar-benchmark"} <= set(entries)
    packages = project["tool"]["setuptools"]["packages"]["find"]["include"]
    for target in entries.values():
        module, _, name = target.partition(":")
        assert f"{module.split('.')[0]}*" in packages, target
        assert callable(getattr(importlib.import_module(module), name)), target
