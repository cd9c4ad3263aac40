"""Set-up and packaging: the README's two command lines (the second installs what the tests need
outside pip), ``.ci/run`` running exactly the README's test line, the package data and
``models/package.xml`` naming only files that exist, the Figure 18 plot leaving
matplotlib's global state alone, and the README naming the map drawing's colours."""

import re
import shutil
import subprocess
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib
import matplotlib.pyplot
import numpy as np
import pytest

from diagrams.mission_runner import plot_explored
from maxq.domains.usar.map_tiles import TILE_MEANING
from systems.map_visualizer import TILE_COLOUR_NAMES

REPO = Path(__file__).resolve().parent.parent
DEPS = REPO / "scripts" / "install_system_deps.sh"


def readme_commands() -> list[str]:
    """The lines of the README's first ```bash block."""
    text = (REPO / "README.md").read_text()
    block = re.search(r"^```bash\n(.*?)^```", text, re.S | re.M)
    assert block, "README.md has no ```bash block"
    return block.group(1).splitlines()


def test_the_readme_opens_with_a_run_line_and_a_test_line_that_sets_up_the_system():
    run, test = readme_commands()[:2]
    assert run.startswith("python3 -m venv .venv") and "scripts/run_mission.py" in run
    assert test.startswith("bash scripts/install_system_deps.sh && python3 -m venv .venv")
    assert test.endswith("python -m pytest")


def test_ci_runs_exactly_the_readme_test_line():
    printed = subprocess.run(["bash", str(REPO / ".ci" / "run"), "--print"], check=True,
                             capture_output=True, text=True).stdout
    assert printed == readme_commands()[1] + "\n"


@pytest.mark.skipif(shutil.which("dot") is None or not Path("/usr/bin/chromium").exists(),
                    reason="needs graphviz and chromium already installed")
def test_system_deps_script_does_nothing_when_all_is_installed():
    done = subprocess.run(["bash", str(DEPS)], capture_output=True, text=True, timeout=30)
    assert (done.returncode, done.stdout, done.stderr) == (0, "", "")


def test_system_deps_script_without_apt_get_names_what_to_install(tmp_path):
    # An empty PATH: no dot, no apt-get.
    done = subprocess.run(["/bin/bash", str(DEPS)], capture_output=True, text=True,
                          env={"PATH": str(tmp_path)}, timeout=30)
    assert done.returncode == 1
    assert "no apt-get" in done.stderr and "graphviz" in done.stderr
    assert "Traceback" not in done.stderr


def test_system_deps_script_installs_what_is_missing_with_apt_get(tmp_path):
    # A PATH without dot, whose apt-get records its arguments and whose id says root.
    log = tmp_path / "apt.log"
    (tmp_path / "apt-get").write_text(f'#!/bin/sh\necho "$*" >> {log}\n')
    (tmp_path / "id").write_text("#!/bin/sh\necho 0\n")
    for tool in ("apt-get", "id"):
        (tmp_path / tool).chmod(0o755)
    (tmp_path / "env").symlink_to(shutil.which("env"))
    done = subprocess.run(["/bin/bash", str(DEPS)], capture_output=True, text=True,
                          env={"PATH": str(tmp_path)}, timeout=30)
    assert done.returncode == 0, done.stderr
    calls = log.read_text().splitlines()
    assert calls[0] == "update -qq"
    assert calls[1].startswith("install -y -qq graphviz")
    assert ("chromium" in calls[1]) == (not Path("/usr/bin/chromium").exists())


def test_every_package_data_pattern_matches_a_file():
    config = tomllib.loads((REPO / "pyproject.toml").read_text())
    for package, patterns in config["tool"]["setuptools"]["package-data"].items():
        for pattern in patterns:
            assert list((REPO / package).glob(pattern)), f"{package}/{pattern} matches nothing"


def test_the_usar_package_describes_the_models_it_holds():
    description = ET.parse(REPO / "models" / "package.xml").getroot().findtext("description")
    named = set(re.findall(r"[\w.-]+\.sdf", description))
    assert named == {p.name for p in (REPO / "models").glob("*.sdf")}


def test_the_explored_plot_leaves_matplotlib_global_state_alone(tmp_path, monkeypatch):
    def forbidden(*_args, **_kwargs):
        raise AssertionError("a library function must not choose the backend or use pyplot")

    monkeypatch.setattr(matplotlib, "use", forbidden)
    monkeypatch.setattr(matplotlib.pyplot, "subplots", forbidden)
    monkeypatch.setattr(matplotlib.pyplot, "figure", forbidden)
    series = {"time_s": np.array([0.0, 10.0, 20.0]), "explored_fraction": np.array([0, .4, 1])}
    path = plot_explored(series, tmp_path / "explored.png", title="t")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob("*.tmp.png"))


def test_the_readme_names_every_tile_colour_of_the_map_drawing():
    text = " ".join((REPO / "README.md").read_text().split())
    for code, colour in TILE_COLOUR_NAMES.items():
        meaning = TILE_MEANING[code].split(" (")[0]
        assert f"{colour} {meaning}" in text, (colour, meaning)
