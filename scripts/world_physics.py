"""How the P3AT meets each cell kind: drives it open loop into small rubble, large rubble, chairs,
desks, victims, decoys and down a ramp, for several world seeds, and tabulates what happened.

The robot starts on the west cell of the middle row of a 5 x 3 cell room with the object in the
middle, all four wheels servoed to ``--speed`` rad/s for ``--duration`` s (no controller: the
worst case of a robot pushing on), with the project's plant settings (discrete steps, lagged
contact). ``--effort`` overrides the wheel effort limit of ``models/p3at.sdf`` (N m), to see how
the robot's torque, not the world, decides whether it rears up at an obstacle.

Writes ``DIR/world_physics.csv`` (one row per kind and seed: how far the chassis got, the cell it
ended in, its highest pitch and roll, whether it went over) and prints a per-kind summary.

Usage:
    python scripts/world_physics.py --out DIR [--seeds 0-11] [--kinds rRcdvxs] [--effort 12]
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, DiscreteContactApproximation
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource
from tqdm import tqdm

from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import check_outputs
from fileio import write_text
from models import MODELS_DIR, PACKAGE_XML
from models.p3at import CHASSIS_HEIGHT
from worlds.sdf import AddWorld
from worlds.spec import make_world_spec

FORMAT_VERSION = 1
KINDS = "rRcdvxs"
OVER_DEG = 60.0  # a pitch or roll beyond this counts as going over


def probe_spec(char: str):
    """The test room: 5 x 3 cells, robot 1 at (1, 0) facing east, the object at (1, 2); a ramp
    is at the east end of a corridor instead (it must descend into a wall)."""
    if char == "s":
        return make_world_spec(["#########", "#1 . . s#", "#########"], name="probe")
    return make_world_spec(["###########", "#. . . . .#", "#         #",
                            f"#1 . {char} . .#", "#         #", "#. . . . .#", "###########"],
                           name="probe")


def p3at_with_effort(effort: float, directory: Path) -> Path:
    """A copy of models/p3at.sdf whose wheel effort limits are ``effort`` (N m)."""
    text = (MODELS_DIR / "p3at.sdf").read_text()
    text, n = re.subn(r"<effort>[^<]*</effort>", f"<effort>{effort}</effort>", text)
    if n == 0:
        raise ValueError("models/p3at.sdf has no <effort> limits to override")
    path = directory / f"p3at_effort_{effort}.sdf"
    path.write_text(text)
    return path


def drive(spec, *, seed: int = 0, wheel_speed: float = 4.0, duration: float = 6.0,
          time_step: float = 0.005, p3at_file: str | os.PathLike | None = None) -> np.ndarray:
    """Drives the P3AT open loop from robot 1's start, facing east. Returns rows
    (t, x, y, z, roll, pitch, yaw) of the chassis every 0.1 s (m, rad)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=time_step)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kLagged)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    AddWorld(plant, spec, seed=seed, parser=parser)
    if p3at_file is None:
        robot = parser.AddModels(url="package://usar/p3at.sdf")[0]
    else:
        robot = parser.AddModels(str(p3at_file))[0]
    plant.Finalize()
    nu = plant.num_actuated_dofs(robot)
    source = builder.AddSystem(ConstantVectorSource(np.r_[np.zeros(nu), np.full(nu, wheel_speed)]))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(robot))
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    chassis = plant.GetBodyByName("chassis", robot)
    x, y = spec.cell_center(*spec.starts[1])
    plant.SetFreeBodyPose(context, chassis, RigidTransform([x, y, CHASSIS_HEIGHT + 0.005]))
    rows = []
    for t in np.arange(0.1, duration + 1e-9, 0.1):
        simulator.AdvanceTo(t)
        X = plant.EvalBodyPoseInWorld(context, chassis)
        rows.append((t, *X.translation(), *RollPitchYaw(X.rotation()).vector()))
    return np.array(rows)


def summarize(char: str, seed: int, rows: np.ndarray, spec) -> dict:
    pitch = math.degrees(np.abs(rows[:, 5]).max())
    roll = math.degrees(np.abs(rows[:, 4]).max())
    end = spec.cell_at(rows[-1, 1], rows[-1, 2])
    return {"kind": char, "seed": seed, "max_x_m": round(float(rows[:, 1].max()), 4),
            "final_row": end[0], "final_col": end[1],
            "max_pitch_deg": round(pitch, 2), "max_roll_deg": round(roll, 2),
            "min_z_m": round(float(rows[:, 3].min()), 4),
            "went_over": int(max(pitch, roll) > OVER_DEG)}


@user_errors
def main(argv: list[str] | None = None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED, seeds=list(range(12)), quiet=True)])
    parser.add_argument("--kinds", default=KINDS, help="cell characters to drive onto")
    parser.add_argument("--speed", type=float, default=4.0, help="wheel speed (rad/s)")
    parser.add_argument("--duration", type=float, default=6.0, help="drive time (s)")
    parser.add_argument("--effort", type=float, help="override the wheel effort limit (N m)")
    args = parser.parse_args(argv)
    check_outputs(args)
    bad = sorted(set(args.kinds) - set(KINDS))
    if bad:
        parser.error(f"unknown cell kind(s) {bad}; expected characters of {KINDS!r}")
    args.out.mkdir(parents=True, exist_ok=True)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        p3at = p3at_with_effort(args.effort, Path(tmp)) if args.effort is not None else None
        jobs = [(c, s) for c in args.kinds for s in args.seeds]
        for char, seed in tqdm(jobs, desc="drives", unit="run", disable=args.quiet):
            spec = probe_spec(char)
            rows = drive(spec, seed=seed, wheel_speed=args.speed, duration=args.duration,
                         p3at_file=p3at)
            results.append(summarize(char, seed, rows, spec))
    buffer = io.StringIO()
    buffer.write(f"# world_physics format {FORMAT_VERSION}; effort "
                 f"{args.effort if args.effort is not None else 'model'} N m, speed "
                 f"{args.speed} rad/s, duration {args.duration} s\n")
    writer = csv.DictWriter(buffer, fieldnames=list(results[0]))
    writer.writeheader()
    writer.writerows(results)
    path = args.out / "world_physics.csv"
    write_text(path, buffer.getvalue())
    print(f"{'kind':>14} {'runs':>4} {'past it':>7} {'went over':>9} {'max pitch (deg)':>15} "
          f"{'min chassis z (m)':>17}")
    for char in args.kinds:
        mine = [r for r in results if r["kind"] == char]
        spec = probe_spec(char)
        row, col = (0, 3) if char == "s" else (1, 2)  # the object's cell
        past = "-" if char == "s" else str(sum(r["final_col"] > col for r in mine))
        pitches = [r["max_pitch_deg"] for r in mine]
        print(f"{spec.kind(row, col):>14} {len(mine):>4} {past:>7} "
              f"{sum(r['went_over'] for r in mine):>9} {min(pitches):7.1f}-{max(pitches):<7.1f} "
              f"{min(r['min_z_m'] for r in mine):17.3f}")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
