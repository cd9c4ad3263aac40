"""Teleoperation: a person explores a world by keyboard in Meshcat (the thesis's Table 7 and
Figure 18 human runs), recorded with the same metrics as the missions.

The mission diagram (:func:`diagrams.mission.MakeMissionDiagram`: the P3AT team with its
senses, the team's FrontierMap, the MissionMonitor, the map drawing) runs in real time with a
:class:`systems.teleop.MeshcatTeleop` driving every robot through its
:class:`systems.command_arbiter.CommandArbiter`; every robot starts under human control (no
executive is in the loop, so a robot toggled to autonomous control stands still). With
``--mode semi-autonomous`` the MAXQ executive (``--policy``, default the shipped policy) drives
the robots instead, learning online, and the person is its Human Control operator: a help
request shows in Meshcat ("HELP robot2: STUCK"), the person takes the robot (T, or a click on
the label), drives it and hands it back (T); the run also ends when every robot's mission is
over, and the metrics count the requests as necessary or unnecessary. Every robot's
latest depth scan is drawn as a point cloud (``--no-point-clouds`` turns it off). Meshcat
listens on localhost only, behind the teleop's proxy (:mod:`systems.teleop_proxy`): the script
prints the page's URL, ``http://127.0.0.1:<port>/?token=<token>`` with a token new each run, and
only that page's key presses and clicks count; a client with another ``Origin`` or without the
token is refused and logged, and one connected to Meshcat's own port is logged and ignored. The
script waits for the page to connect before the clock starts (``--no-wait`` starts at once).

Keys: arrows drive the selected robot (up FORWARD, down BACKWARD, left/right a quarter turn),
1-9 select a robot, T toggles human/autonomous control, S scans, V tags a victim in the cell
ahead; the "Finish" button ends the run. The run also ends at ``--max-sim-time`` or on Ctrl-C;
in all three cases ``metrics.json``, ``timeseries.csv`` and the Figure 18 style ``explored.png``
are written to ``--out`` as missions write them
(:meth:`diagrams.mission.MissionDiagram.write_metrics` after one last monitor poll, with the mission runner's ``real_time_factor``, ``finished``,
``policy``, ``seed`` and ``time_to_coverage_s``; control mode ``teleoperated`` or
``semi-autonomous (person)``), plus ``end_reason`` and per robot the primitives and tags the
person sent (``operator``).

Usage:
    python scripts/teleop.py --world world3 --robots 1 [--out out/teleop] [--max-sim-time 1800]
    python scripts/teleop.py --world world4 --robots 3 --mode semi-autonomous
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from diagrams.cli import common, make_parser, positive_float, user_errors
from diagrams.preflight import check_outputs
from diagrams.mission_runner import (DEFAULT_POLICY, load_mission_learner, plot_explored,
                                     time_to_coverage)
from diagrams.rescue import resolve_world
from diagrams.scenario import RobotConfig, Scenario, with_control_mode
from maxq.persistence import PolicyFileError
from diagrams.teleop import MakeTeleopDiagram, MakeTeleopSimulator
from systems.teleop_state import TeleopConfig
from worlds.headings import HEADINGS
from worlds.spec import load_world_spec

FINISH = "Finish"
STEP = 0.1  # s of simulated time between checks of the Finish button and the time limit


def _parser() -> argparse.ArgumentParser:
    p = make_parser(__doc__, parents=[common(
        world="world3", robots=1, seed=0, out=Path("out/teleop"), mode="teleoperated",
        mode_choices=("teleoperated", "semi-autonomous"))])
    p.add_argument("--heading", default="east", choices=HEADINGS,
                   help="every robot's start heading")
    p.add_argument("--max-sim-time", type=positive_float, default=1800.0, metavar="T",
                   help="time limit (in simulated seconds)")
    p.add_argument("--no-wait", action="store_true",
                   help="start at once instead of waiting for a browser to connect")
    p.add_argument("--policy", type=Path, default=None,
                   help="semi-autonomous: policy file of scripts/train_maxq.py (default: the "
                        "shipped policy); --untrained starts from empty tables")
    p.add_argument("--untrained", action="store_true", help="semi-autonomous: empty tables")
    p.add_argument("--no-point-clouds", action="store_true",
                   help="do not draw the robots' latest depth scans as point clouds")
    p.add_argument("--realtime-rate", type=float, default=1.0,
                   help="target real-time rate (1 = real time, as a person drives; 0 = as fast "
                        "as possible)")
    p.epilog = ("--mode teleoperated: the person drives every robot; semi-autonomous: the MAXQ "
                "executive drives them and the person answers its help requests")
    return p


def build_scenario(args) -> Scenario:
    """The Scenario of the command line; raises ValueError naming the bad option."""
    spec = load_world_spec(resolve_world(args.world))
    if not 1 <= args.robots <= 9:
        raise ValueError(f"--robots must be 1..9, got {args.robots}")
    missing = [k for k in range(1, args.robots + 1) if k not in spec.starts]
    if missing:
        raise ValueError(f"--robots {args.robots}: world {spec.name!r} has no start cell for "
                         f"robot(s) {missing} (its plan has starts {sorted(spec.starts)})")
    if not args.max_sim_time > 0:
        raise ValueError(f"--max-sim-time must be > 0 (in s), got {args.max_sim_time}")
    scenario = Scenario(world=args.world, random_seed=args.seed,
                        robots=[RobotConfig(number=k, heading=args.heading)
                                for k in range(1, args.robots + 1)],
                        point_clouds=not args.no_point_clouds)
    if args.mode == "semi-autonomous":
        scenario = with_control_mode(scenario, args.mode)
    return scenario


def _learner(args):
    """The semi-autonomous run's MAXQ learner: ``--policy`` (default the shipped policy), or
    empty tables with ``--untrained``; a missing or bad policy file is a command-line error."""
    policy = None if args.untrained else (args.policy or DEFAULT_POLICY)
    if policy is not None and not Path(policy).is_file():
        _parser().error(f"--policy {policy}: no such file (train one with "
                        "scripts/train_maxq.py, or pass --untrained)")
    try:
        return load_mission_learner(policy, args.mode)
    except PolicyFileError as e:
        _parser().error(f"--policy: {e} (retrain it, or pass --untrained)")


def _run(simulator, teleop, *, max_sim_time: float, semi: bool) -> str:
    """Advances ``simulator`` in steps of STEP until the time limit, the Finish button, every
    robot's mission being over (``semi``) or Ctrl-C; returns why the run ended."""
    context = simulator.get_context()
    try:
        while context.get_time() < max_sim_time:
            teleop.proxy.check_direct_connections()
            if teleop.controls.GetButtonClicks(FINISH) > 0:
                return "finished by the operator"
            if semi and teleop.diagram.GetOutputPort("mission_done").Eval(context)[0] > 0.5:
                return "every robot's mission is over"
            simulator.AdvanceTo(min(max_sim_time, context.get_time() + STEP))
    except KeyboardInterrupt:
        return "interrupted (Ctrl-C)"
    return "time limit"


@user_errors
def main(argv=None) -> dict:
    args = _parser().parse_args(argv)
    check_outputs(args)
    try:
        scenario = build_scenario(args)
    except ValueError as e:
        _parser().error(str(e))
    semi = args.mode == "semi-autonomous"
    teleop = MakeTeleopDiagram(scenario=scenario, teleop=TeleopConfig(initial_human=not semi),
                               learner=_learner(args) if semi else None)
    controls = teleop.controls  # the buttons, clicked only by the teleop's own page
    controls.AddButton(FINISH)
    simulator = MakeTeleopSimulator(teleop=teleop, scenario=scenario)
    simulator.set_target_realtime_rate(args.realtime_rate)
    context = simulator.get_context()
    print(f"Teleop page: {teleop.url}  (open it in a browser; only this URL works; keys: arrows "
          f"drive, 1-9 select, T human/autonomous, S scan, V tag victim ahead; '{FINISH}' ends "
          "the run)", flush=True)
    if not args.no_wait:
        print("waiting for the page to connect ...", flush=True)
        while teleop.proxy.num_sessions == 0:
            time.sleep(0.1)
    simulator.Initialize()
    start = time.monotonic()
    reason = _run(simulator, teleop, max_sim_time=args.max_sim_time, semi=semi)
    wall = time.monotonic() - start
    teleop.close()
    # One more monitor poll so the metrics see the final map (as the mission runner does).
    monitor = teleop.mission.monitor
    simulator.set_target_realtime_rate(0.0)
    simulator.AdvanceTo(context.get_time() + monitor.config.period)
    requests = (0, 0)
    if semi:
        executive = teleop.mission.executive
        log = executive.get_state(executive.GetMyContextFromRoot(context)).team.log
        requests = (log.human_necessary, log.human_unnecessary)
    series = monitor.series(teleop.mission.monitor_context(context))
    operator = teleop.teleop_state(context)
    extra = {
        "real_time_factor": context.get_time() / wall if wall > 0 else None,
        "finished": reason in ("finished by the operator", "every robot's mission is over"),
        "end_reason": reason,
        "policy": (None if args.untrained else str(args.policy or DEFAULT_POLICY))
        if semi else None,
        "seed": args.seed,
        "time_to_coverage_s": time_to_coverage(series),
        "operator": {name: {"primitives_sent": r.sent, "tags": r.tag_serial}
                     for name, r in zip(teleop.robots, operator.robots)},
    }
    control_mode = f"{args.mode} (person)" if semi else args.mode
    paths = teleop.write_metrics(context, args.out, wall_time_s=wall, control_mode=control_mode,
                                 human_requests=requests, extra=extra)
    figure = plot_explored(series, Path(args.out) / "explored.png",
                           title=f"{teleop.spec.name}, {args.robots} robot(s), {control_mode}")
    metrics = json.loads(paths[0].read_text())
    print(f"{reason} at t = {context.get_time():.1f} s (wall {wall:.1f} s): explored "
          f"{100 * metrics['explored_fraction']:.1f}%, victims {metrics['victims_found']}/"
          f"{metrics['victims_total']}, false tags {metrics['false_tags']}, collisions "
          f"{metrics['collisions']}, incapacitations {metrics['incapacitations']}")
    print(f"wrote {paths[0]}, {paths[1]} and {figure}")
    return metrics


def console(argv=None) -> int:
    """The ``usar-teleop`` entry point: :func:`main` (its metrics are in the files it wrote);
    exit status 0, or 2 for a user error (:func:`diagrams.cli.user_errors`)."""
    result = main(argv)
    return result if isinstance(result, int) else 0


if __name__ == "__main__":
    sys.exit(console(sys.argv[1:]))
