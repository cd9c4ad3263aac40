"""scripts/usarsim_server.py: prints where it listens, serves a client in real time and stops by
itself at --max-sim-time; --record / --replay round trip. A few seconds of wall time."""

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from systems.gamebots.client import GamebotsClient

REPO = Path(__file__).resolve().parents[1]
HALL = """name: script_hall
cell_size: 0.6
wall_height: 0.5
floor: |
  #########
  #1 . . .#
  #########
"""


def _server(tmp_path, *args):
    world = tmp_path / "hall.yaml"
    world.write_text(HALL)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.Popen([sys.executable, str(REPO / "scripts" / "usarsim_server.py"),
                             "--world", str(world), "--pool", "1", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=REPO)


def test_the_server_listens_on_loopback_runs_in_real_time_and_replays(tmp_path):
    log = tmp_path / "session.jsonl"
    server = _server(tmp_path, "--port", "0", "--max-sim-time", "2.5", "--record", str(log))
    try:
        line = server.stdout.readline()
        match = re.search(r"listening on 127\.0\.0\.1:(\d+)", line)
        assert match, (line, server.stderr.read() if server.poll() is not None else "")
        started = time.monotonic()
        client = GamebotsClient(("127.0.0.1", int(match.group(1))))
        client.send("INIT {ClassName USARBot.P3AT} {Start Start1}")
        client.send("DRIVE {Left 2} {Right 2}")
        assert server.wait(timeout=60) == 0
        elapsed = time.monotonic() - started
        client.receive()
        client.close()
    finally:
        if server.poll() is None:
            server.kill()
    assert client.lines[0].startswith("NFO {Gametype BotDeathMatch} {Level script_hall}")
    assert client.messages("SEN", "GroundTruth")
    assert elapsed > 1.5  # real time: 2.5 simulated seconds took about as long
    kinds = [json.loads(line)["kind"] for line in log.read_text().splitlines()]
    assert kinds[:3] == ["connect", "line", "line"]
    replay = _server(tmp_path, "--replay", str(log), "--rate", "0", "--max-sim-time", "2.5")
    out, _ = replay.communicate(timeout=60)
    assert replay.returncode == 0
    sent = [line.split(" ", 1)[1] for line in out.splitlines() if line[:1].isdigit()]
    # The replay answers as the live server did: the same GroundTruth messages.
    live = [line for line in client.lines if "GroundTruth" in line]
    assert [line for line in sent if "GroundTruth" in line][:len(live)] == live
