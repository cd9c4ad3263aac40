"""SocketMissionClient: the MAXQ mission as a Gamebots client of a separate server process.

The thesis's architecture end to end (Figure 8, issue 26 item 4): a ``scripts/usarsim_server.py``
process holds the world, the plant and the sensors; this client opens one connection per robot,
``INIT`` s each at its world start (``{Start Start<k>} {Name robot<k>}``), reads the scanners'
and the victim sensor's mounts with ``GETGEO``, and runs the mission diagram
(:func:`diagrams.mission.MakeMissionDiagram` around
:func:`diagrams.socket_rescue.MakeSocketRescueDiagram`: the MaxqExecutive, FrontierMap, move
controllers, scan assemblers, categorizers and MissionMonitor) on what the sockets carry, sending
the move controllers' wheel speeds back as ``DRIVE``.

Time: the client's simulator follows the server's ``{Time}`` stamps. With ``lockstep`` (our
protocol extension, :mod:`systems.gamebots.lockstep`; start the server with ``--lockstep N``
for N robots) the server waits at every pump for the client's ``SYNC``: each server step, the
client takes in every message up to the server's ``SYNC {Time t}``, advances its diagram to
``t``, sends each robot's DRIVE and answers ``SYNC {Time t}``: the same mission every run.
Without it the server runs on the wall clock and the client advances to the newest stamp it has
received, as a USARSim client would (the mission then depends on both processes' speed).

The robots' senses are the server's: INS, RangeScanner and VictSensor messages only. The
GroundTruth messages feed the MissionMonitor alone (explored cells are scored from the team
map, victims from the tags; the robots never read ground truth), and no contact reaches the
wire, so the metrics count no collisions. The results are those of
:func:`diagrams.mission_runner.run_mission` (``metrics.json``, ``timeseries.csv``,
``explored.png`` in ``options.out``)::

    result = SocketMissionClient(("127.0.0.1", 3000), options, lockstep=True).run()
"""

from __future__ import annotations

import select
import time

import numpy as np

from diagrams.mission import MakeMissionDiagram
from diagrams.mission_runner import (MissionOptions, MissionResult, finish_mission,
                                     mission_policy, mission_simulator)
from diagrams.socket_rescue import MakeSocketRescueDiagram
from models.p3at import SCANNER_DIRECTIONS
from systems.gamebots.client import GamebotsClient
from systems.gamebots.lockstep import SYNC, is_sync, sync_message
from systems.gamebots.protocol import EOL, ProtocolError, parse_line
from systems.gamebots.vehicle import SCANNER_NAMES, VICTIM_SENSOR_NAME
from systems.gamebots.wire_readings import geo_mounts, message_time


class SocketMissionClient:
    """One mission of ``options`` driven over a Gamebots server's socket.

    Args:
        address: (host, port) of the server.
        options: the mission (scenario: world, robots, seed, time limit, ...; policy; out).
        lockstep: hold the server's clock with SYNC (the server must run ``--lockstep``).
        timeout: the longest wait for the server (in s of wall clock).
        learner: overrides ``options``'s policy (as :func:`run_mission`'s ``learner``).
    """

    def __init__(self, address, options: MissionOptions, *, lockstep: bool = True,
                 timeout: float = 120.0, learner=None):
        options.validate()
        self._address, self._options = tuple(address), options
        self._lockstep, self._timeout, self._learner = bool(lockstep), float(timeout), learner
        self._names = [r.name for r in options.scenario.robots]
        self._conns: dict[str, GamebotsClient] = {}
        self._time = 0.0  # the newest server time seen (s)
        self.steps = 0  # server steps taken in

    def run(self) -> MissionResult:
        """Connects, runs the mission to ``mission_done`` or the scenario's time limit, writes
        the results, disconnects; returns them."""
        try:
            pending = self._connect()
            mission, simulator = self._build(pending)
            wall0 = time.perf_counter()
            finished = self._loop(mission, simulator, pending)
            wall = time.perf_counter() - wall0
            return finish_mission(mission, simulator, self._options, wall=wall,
                                  finished=finished)
        finally:
            for conn in self._conns.values():
                conn.close()

    # ---- the connection ------------------------------------------------------------------------
    def _connect(self) -> dict:
        """Opens the connections, INITs every robot, asks for the mounts and (lockstep) opts
        in; returns each robot's lines up to the first step."""
        for name in self._names:
            self._conns[name] = GamebotsClient(self._address, timeout=self._timeout,
                                               keep_lines=False)
        for r in self._options.scenario.robots:
            conn = self._conns[r.name]
            conn.send(f"INIT {{ClassName USARBot.P3AT}} {{Start Start{r.number}}} "
                      f"{{Name {r.name}}}")
            conn.send("GETGEO {Type RangeScanner}")
            conn.send("GETGEO {Type VictSensor}")
            conn.wait_sent()
        if self._lockstep:
            for conn in self._conns.values():
                conn.send(f"{SYNC} {{Time 0}}")
        return self._read_step(replies=2)

    def _read_step(self, replies: int = 0) -> dict:
        """Every robot's lines of the next server step: up to its ``SYNC`` (lockstep), or
        whatever has arrived once some has (else), and at least ``replies`` GEO or ERR
        answers on each connection. Sets the step's server time."""
        lines = {name: [] for name in self._names}
        waiting = set(self._names)
        deadline = time.monotonic() + self._timeout
        while waiting:
            if time.monotonic() > deadline:
                raise TimeoutError(f"no step from the Gamebots server at {self._address} "
                                   f"within {self._timeout:g} s")
            select.select([self._conns[name] for name in sorted(waiting)], [], [], 0.5)
            for name in sorted(waiting):
                for line in self._conns[name].receive():
                    lines[name].append(line)
                    self._take_time(line, name, waiting)
            answered = all(sum(line.startswith(("GEO", "ERR")) for line in got) >= replies
                           for got in lines.values())  # lockstep: they precede the SYNC
            if not self._lockstep and answered and any(lines.values()):
                break
            closed = [name for name, conn in self._conns.items() if conn.closed]
            if closed:
                raise ConnectionError("the Gamebots server closed the connection of "
                                      f"{', '.join(closed)}")
        self.steps += 1
        return lines

    def _take_time(self, line: str, name: str, waiting: set) -> None:
        if self._lockstep and not is_sync(line):
            return
        try:
            t = message_time(parse_line(line))
        except ProtocolError:
            return
        if t == t:  # not NaN
            self._time = max(self._time, t)
            if self._lockstep:
                waiting.discard(name)

    def _send(self, name: str, line: str) -> None:
        self._conns[name].send(line.removesuffix(EOL))

    # ---- the diagram ---------------------------------------------------------------------------
    def _build(self, pending: dict):
        """The mission diagram, from the GEO replies among the first lines."""
        mounts, victim = None, None
        for line in pending[self._names[0]]:
            try:
                command = parse_line(line)
            except ProtocolError:
                continue
            if command.name == "GEO" and command.get("Type") == "RangeScanner":
                found = geo_mounts(command)
                mounts = np.array([found[SCANNER_NAMES[d]] for d in SCANNER_DIRECTIONS])
            elif command.name == "GEO" and command.get("Type") == "VictSensor":
                victim = geo_mounts(command)[VICTIM_SENSOR_NAME][:3, 3]
            elif command.name == "ERR":
                raise ConnectionError(f"the Gamebots server refused: {line}")
        if mounts is None or victim is None:
            raise ConnectionError("the Gamebots server did not answer GETGEO")
        options = self._options
        scenario = options.scenario
        rescue = MakeSocketRescueDiagram(scenario=scenario, mounts=mounts, victim_mount=victim,
                                         send=self._send)
        learner = self._learner or mission_policy(
            options.method, options.policy, num_robots=len(scenario.robots),
            mode=scenario.control_mode)
        mission = MakeMissionDiagram(scenario=scenario, learner=learner, rescue=rescue)
        return mission, mission_simulator(mission, scenario)

    def _loop(self, mission, simulator, pending: dict) -> bool:
        """Server steps until ``mission_done`` (True) or the time limit (False)."""
        rescue = mission.rescue
        context = simulator.get_mutable_context()
        sensors = rescue.sensors.GetMyMutableContextFromRoot(context)
        sink = rescue.sink.GetMyContextFromRoot(context)
        done = mission.diagram.GetOutputPort("mission_done")
        limit = self._options.scenario.simulation_duration
        started = False
        while True:
            for name, lines in pending.items():
                rescue.sensors.push(sensors, name, lines)
            readings = rescue.sensors.readings(sensors)
            if not started and all(readings[n].ins_time == readings[n].ins_time
                                   for n in self._names):
                context.SetTime(self._time)  # the robots' senses begin now
                simulator.Initialize()
                started = True
            elif started and self._time > context.get_time():
                simulator.AdvanceTo(self._time)
            if started:
                rescue.sink.ForcedPublish(sink)
                if done.Eval(context)[0] > 0.5:
                    return True
                if context.get_time() >= limit - 1e-9:
                    return False
            if self._lockstep:
                for conn in self._conns.values():
                    conn.send(sync_message(self._time).removesuffix(EOL))
            pending = self._read_step()


__all__ = ["SocketMissionClient"]
