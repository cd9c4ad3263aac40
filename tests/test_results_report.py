"""diagrams.results_report: a report is stamped with the exact command and the commit, and the
same inputs write the same file (here end to end through ``scripts/evaluate.py --report``)."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from diagrams import results_report as rr

REPO = Path(__file__).resolve().parents[1]
EVALUATE = REPO / "scripts" / "evaluate.py"


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=repo,
                          check=True, capture_output=True, text=True).stdout.strip()


@pytest.fixture()
def repo(tmp_path):
    """A git repository with one committed script and one committed report."""
    root = tmp_path / "repo"
    (root / "scripts").mkdir(parents=True)
    (root / "docs" / "results").mkdir(parents=True)
    (root / "scripts" / "measure.py").write_text("print(1)\n")
    (root / "docs" / "results" / "old.md").write_text("old\n")
    _git(root, "init", "-q")
    _git(root, "add", "-A")
    _git(root, "commit", "-q", "-m", "start")
    return root


def test_the_stamp_holds_the_command_and_the_commit(repo, tmp_path):
    path = rr.write_report(tmp_path / "r.md", title="A table", body="| a |\n|---|\n| 1 |",
                           script=repo / "scripts" / "measure.py",
                           argv=["--seeds", "0", "1", "--out", "out dir"], repo=repo)
    head = _git(repo, "rev-parse", "--short", "HEAD")
    lines = path.read_text().splitlines()
    assert lines[1] == "# A table"
    assert "- command: `python scripts/measure.py --seeds 0 1 --out 'out dir'`" in lines
    assert f"- commit: `{head}`" in lines
    assert lines[-1] == "| 1 |"


def test_a_changed_tracked_file_marks_the_commit_dirty_but_a_report_does_not(repo):
    head = _git(repo, "rev-parse", "--short", "HEAD")
    (repo / "docs" / "results" / "old.md").write_text("regenerated\n")
    (repo / "untracked.txt").write_text("x\n")
    assert rr.commit_stamp(repo) == head
    (repo / "scripts" / "measure.py").write_text("print(2)\n")
    assert rr.commit_stamp(repo) == head + "+dirty"


def test_outside_a_checkout_the_commit_is_unknown(tmp_path):
    assert rr.commit_stamp(tmp_path) == "unknown"


def test_report_body_drops_only_the_commit_line():
    a = rr.render_report(title="T", body="x", command="python s.py", commit="abc", script="s")
    b = rr.render_report(title="T", body="x", command="python s.py", commit="def+dirty",
                         script="s")
    assert a != b and rr.report_body(a) == rr.report_body(b)
    assert "python s.py" in rr.report_body(a) and "abc" not in rr.report_body(a)


def test_the_same_evaluation_writes_the_same_report(tmp_path):
    spec = importlib.util.spec_from_file_location("evaluate_for_report", EVALUATE)
    evaluate = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = evaluate
    try:
        spec.loader.exec_module(evaluate)
        argv = ["--maps", "2", "--seed", "0", "--mode", "autonomous",
                "--out", str(tmp_path / "eval"), "--report", str(tmp_path / "eval.md")]
        texts = []
        for _ in range(2):
            assert evaluate.main(argv) == 0
            texts.append((tmp_path / "eval.md").read_bytes())
    finally:
        sys.modules.pop(spec.name, None)
    assert texts[0] == texts[1]
    text = texts[0].decode()
    assert f"- command: `python scripts/evaluate.py {' '.join(argv)}`" in text
    assert f"- commit: `{rr.commit_stamp()}`" in text
    assert "| frontier | autonomous | 1 |" in text and "wall" not in text


def test_every_checked_in_report_carries_its_stamp():
    reports = sorted(p for p in (REPO / "docs" / "results").glob("*.md") if p.name != "README.md")
    assert reports, "docs/results/ holds no report"
    for path in reports:
        lines = path.read_text().splitlines()
        assert lines[0].startswith("<!-- Written by scripts/"), path
        assert lines[3].startswith("- command: `python scripts/"), path
        assert f"--report docs/results/{path.name}" in lines[3], path
        assert lines[4].startswith("- commit: `"), path


def test_the_benchmark_report_lists_every_section_and_says_it_is_timings():
    spec = importlib.util.spec_from_file_location("benchmark_for_report",
                                                  REPO / "scripts" / "benchmark.py")
    benchmark = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(benchmark)
    text = benchmark.report_markdown({
        "machine": {"cpus": 2, "python": "3.11.7", "python_reference_s": 0.111},
        "sections": {"maxq": {"steps_per_s": 900.0}, "mission": {"real_time_factor": 11.2}}})
    assert text.startswith("Timings: a rerun gives other numbers.")
    assert "## maxq" in text and "| steps_per_s | 900.0 |" in text
    assert "## mission" in text and "| real_time_factor | 11.2 |" in text
