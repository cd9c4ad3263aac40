"""Figure 13 of the thesis: self-correction of position and heading errors after climbing rubble.

One P3AT drives 100 movements under INS feedback on the Figure 13 corridor
(``worlds/fig13_corridor.yaml``): 57 FORWARD moves east on flat floor, entering a small rubble
pile at movement 33, a right turn (ROTATE_RIGHT) at movement 58, then 42 FORWARD moves south.
After each movement the ground-truth pose is compared with the movement's target (cell centre and
heading):

    DIR/error_convergence.csv   one row per movement, columns CSV_COLUMNS
    DIR/error_convergence.png   position and heading error vs movement
    DIR/error_vs_speed.csv      with --speeds: one row per wheel speed (the thesis's Table 4 study)

Usage:
    python scripts/error_convergence.py --out DIR [--speeds 0.3,1.5,3,6] [--scenario NAME]
        [--scenario-text YAML] [--report FILE.md]

Default settings (scenario ``Fig13`` of ``diagrams/scenarios.yaml``): plant step 10 ms (lagged
contact approximation), the ``default`` speed profile (3 rad/s straight, 1.5 rad/s turning,
0.33 m/s), controller and INS at 50 Hz, rubble pile of world seed 4. The 100 movements take about
four simulated minutes. ``--speeds`` sets both the straight and the turning wheel speed of each
run (Table 4 uses 0.3 rad/s for both; 0.3 rad/s takes ~35 simulated minutes per run).
``--report FILE.md`` also writes the summary (errors and recovery per run, no wall time) as
stamped Markdown (:mod:`diagrams.results_report`), as ``docs/results/figure13.md`` is.
"""

import csv
import io
import math
import sys
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from tqdm import tqdm

from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import check_outputs
from diagrams.driver import PrimitiveDriver
from diagrams.rescue import MakeRescueDiagram, MakeSimulator
from diagrams.results_report import markdown_table, write_report
from diagrams.scenario import Scenario, load_scenario
from diagrams.typed_yaml import load_typed
from fileio import atomic_path, write_text
from systems.ins import wrap_angle
from systems.primitives import Primitive, Status

CSV_COLUMNS = ("movement", "target_x", "target_y", "target_yaw", "true_x", "true_y", "true_yaw",
               "ins_x", "ins_y", "ins_yaw", "position_error_m", "heading_error_rad")
SPEED_COLUMNS = ("wheel_speed", "flat_mean_position_error_m", "rubble_peak_position_error_m",
                 "max_position_error_m",
                 "final_position_error_m", "flat_mean_heading_error_rad",
                 "max_heading_error_rad", "recovery_movements", "stuck_movements", "sim_time_s",
                 "wall_time_s")
FIG13_WORLD = "worlds/fig13_corridor.yaml"
RUBBLE_MOVEMENT = 33
TURN_MOVEMENT = 58
NUM_MOVEMENTS = 100


def l_corridor_yaml(*, name: str = "fig13_corridor", moves_east: int = TURN_MOVEMENT - 1,
                    moves_south: int = NUM_MOVEMENTS - TURN_MOVEMENT,
                    rubble_col: int = RUBBLE_MOVEMENT) -> str:
    """The world spec text of the L-shaped corridor: three cells wide, robot 1 at the west end
    of the middle lane (row 1, col 0) facing east, ``moves_east`` cells to the turn cell
    (row 1, col moves_east), then ``moves_south`` cells south; small rubble at (1, rubble_col),
    entered at movement ``rubble_col``. Void elsewhere. ``worlds/fig13_corridor.yaml`` is the
    default call's output."""
    if not 0 < rubble_col < moves_east or moves_south < 1:
        raise ValueError("expected 0 < rubble_col < moves_east and moves_south >= 1")
    W, H = moves_east + 2, moves_south + 3
    real = {(r, c) for r in range(3) for c in range(W)} | \
        {(r, c) for r in range(H) for c in range(W - 3, W)}
    plan = [[" "] * (2 * W + 1) for _ in range(2 * H + 1)]
    for r, c in real:
        plan[2 * r + 1][2 * c + 1] = "."
    plan[3][1], plan[3][2 * rubble_col + 1] = "1", "r"
    for pr in range(2 * H + 1):  # edges: wall between a real cell and void / outside
        for pc in range((pr + 1) % 2, 2 * W + 1, 2):
            if pr % 2:
                a, b = (pr // 2, (pc - 2) // 2), (pr // 2, pc // 2)
            else:
                a, b = ((pr - 2) // 2, pc // 2), (pr // 2, pc // 2)
            plan[pr][pc] = "#" if (a in real) != (b in real) else " "
    for pr in range(0, 2 * H + 1, 2):  # posts: wherever a wall edge meets
        for pc in range(0, 2 * W + 1, 2):
            near = [(pr, pc - 1), (pr, pc + 1), (pr - 1, pc), (pr + 1, pc)]
            if any(0 <= a <= 2 * H and 0 <= b <= 2 * W and plan[a][b] == "#" for a, b in near):
                plan[pr][pc] = "#"
    header = (
        f"# Figure 13 corridor (thesis section 3.1.5), written by\n"
        f"# scripts/error_convergence.py:l_corridor_yaml(moves_east={moves_east}, "
        f"moves_south={moves_south}, rubble_col={rubble_col}).\n"
        f"# An L-shaped corridor three cells wide, void elsewhere. Robot 1 starts in the middle\n"
        f"# lane at (row 1, col 0) facing east; movements 1-{moves_east} go east, entering the "
        f"small\n# rubble at (row 1, col {rubble_col}) at movement {rubble_col}; movement "
        f"{moves_east + 1} is the right turn at\n# (row 1, col {moves_east}); movements "
        f"{moves_east + 2}-{moves_east + 1 + moves_south} go south to (row {moves_south + 1}, "
        f"col {moves_east}).\n"
        "# Three cells wide because a P3AT turning in place sweeps a circle of radius 0.34 m (its\n"
        "# wheel corners), more than half a 0.6 m cell: in a one-cell corridor the turn jams.\n")
    body = "".join("  " + "".join(line) + "\n" for line in plan)
    return header + f"name: {name}\ncell_size: 0.6\nwall_height: 0.5\nfloor: |\n" + body


def figure13_plan(*, rubble_at: int = RUBBLE_MOVEMENT, turn_at: int = TURN_MOVEMENT,
                  total: int = NUM_MOVEMENTS) -> list[Primitive]:
    """The movement list: FORWARD everywhere except ROTATE_RIGHT at movement ``turn_at``
    (1-based). ``rubble_at`` is where the world puts the rubble (the plan itself is straight)."""
    if not 1 <= rubble_at < turn_at <= total:
        raise ValueError(f"expected 1 <= rubble_at < turn_at <= total, got {rubble_at}, "
                         f"{turn_at}, {total}")
    return [Primitive.ROTATE_RIGHT if m == turn_at else Primitive.FORWARD
            for m in range(1, total + 1)]


def run_movements(scenario: Scenario, plan: list[Primitive], *, progress: bool = True,
                  timeout: float = 120.0) -> dict:
    """Runs ``plan`` on robot 1 of ``scenario``; returns rows (one dict per movement), the
    statuses, simulated and wall time."""
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    driver = PrimitiveDriver(simulator, rescue, scenario.robots[0].name)
    rows, statuses = [], []
    start_wall = time.perf_counter()
    for movement, primitive in enumerate(tqdm(plan, desc="movements", disable=not progress,
                                              leave=False), start=1):
        result = driver.run(primitive, timeout=timeout)
        statuses.append(result.status)
        target, truth, ins = result.target, result.ground_truth_pose, result.ins_pose
        rows.append({
            "movement": movement,
            "target_x": target[0], "target_y": target[1], "target_yaw": target[2],
            "true_x": truth[0], "true_y": truth[1], "true_yaw": truth[5],
            "ins_x": ins[0], "ins_y": ins[1], "ins_yaw": ins[5],
            "position_error_m": math.hypot(truth[0] - target[0], truth[1] - target[1]),
            "heading_error_rad": float(wrap_angle(truth[5] - target[2])),
        })
    return {"rows": rows, "statuses": statuses,
            "sim_time_s": simulator.get_context().get_time(),
            "wall_time_s": time.perf_counter() - start_wall, "spec": rescue.spec}


def csv_text(rows: list[dict]) -> str:
    """The CSV text of the rows (fixed column order, repr-exact floats)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for row in rows:
        writer.writerow([row["movement"]] + [repr(float(row[c])) for c in CSV_COLUMNS[1:]])
    return out.getvalue()


def summarize(rows: list[dict], statuses, *, rubble_at: int, turn_at: int,
              tolerance: float, cell_at) -> dict:
    """Flat-floor error statistics, the peak after the rubble and after the turn, and how many
    movements it takes to fall back below the flat-floor bound.

    The bound comes from the flat floor (the movements before the rubble): their error mean + 3
    standard deviations, scaled by sqrt(all movements / flat movements) because the part of the
    error the robot cannot see, the INS random walk, grows with the square root of the distance
    driven, plus the controller's stopping tolerance ``tolerance`` (m). ``cell_at(x, y)`` maps a
    point to its cell.
    """
    pos = np.array([r["position_error_m"] for r in rows])
    head = np.abs(np.array([r["heading_error_rad"] for r in rows]))
    flat = pos[:rubble_at - 1]
    bound = float((flat.mean() + 3 * flat.std()) * math.sqrt(len(pos) / len(flat)) + tolerance)
    off_cell = sum(cell_at(r["true_x"], r["true_y"]) != cell_at(r["target_x"], r["target_y"])
                   for r in rows)

    def recovery(after: int) -> int | None:
        # Movements after ``after`` (1-based) until the error is back below the bound for good
        # (three movements in a row).
        for m in range(after, len(pos) - 2):
            if np.all(pos[m:m + 3] < bound):
                return m + 1 - after
        return None

    return {
        "movements": len(rows),
        "flat_mean_position_error_m": float(flat.mean()),
        "flat_max_position_error_m": float(flat.max()),
        "flat_mean_heading_error_rad": float(head[:rubble_at - 1].mean()),
        "bound_m": bound,
        "rubble_peak_position_error_m": float(pos[rubble_at - 1:turn_at - 1].max()),
        "rubble_peak_movement": int(np.argmax(pos[rubble_at - 1:turn_at - 1]) + rubble_at),
        "rubble_recovery_movements": recovery(rubble_at),
        "turn_peak_position_error_m": float(pos[turn_at - 1:].max()),
        "turn_recovery_movements": recovery(turn_at),
        "max_position_error_m": float(pos.max()),
        "max_heading_error_rad": float(head.max()),
        "final_position_error_m": float(pos[-1]),
        "stuck_movements": int(sum(s == Status.STUCK for s in statuses)),
        "stuck_at": [m + 1 for m, s in enumerate(statuses) if s == Status.STUCK],
        "unfinished_movements": int(sum(s == Status.BUSY for s in statuses)),
        "off_cell_movements": int(off_cell),
    }


def plot(rows: list[dict], path: Path, *, rubble_at: int, turn_at: int, bound: float,
         title: str) -> None:
    m = [r["movement"] for r in rows]
    fig = Figure(figsize=(8, 6))  # no pyplot: no backend, no global figure registry
    axes = fig.subplots(2, 1, sharex=True)
    axes[0].plot(m, [100 * r["position_error_m"] for r in rows], ".-", label="ground truth")
    axes[0].plot(m, [100 * math.hypot(r["ins_x"] - r["target_x"], r["ins_y"] - r["target_y"])
                     for r in rows], "-", color="C7", lw=1, label="INS estimate vs target")
    axes[0].axhline(100 * bound, color="gray", ls=":", label="flat-floor bound")
    axes[0].set_ylabel("position error [cm]")
    axes[1].plot(m, [math.degrees(r["heading_error_rad"]) for r in rows], ".-", color="C1")
    axes[1].set_ylabel("heading error [deg]")
    axes[1].set_xlabel("movement")
    for ax in axes:
        ax.axvline(rubble_at, color="C3", ls="--", label="rubble")
        ax.axvline(turn_at, color="C2", ls="--", label="right turn")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[0].set_title(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)


def experiment(scenario: Scenario, out_dir: Path, *, progress: bool = True,
               rubble_at: int = RUBBLE_MOVEMENT, turn_at: int = TURN_MOVEMENT,
               total: int = NUM_MOVEMENTS) -> dict:
    """Runs the experiment, writes the CSV and PNG into ``out_dir``, returns the summary."""
    out_dir.mkdir(parents=True, exist_ok=True)
    run = run_movements(scenario, figure13_plan(rubble_at=rubble_at, turn_at=turn_at,
                                                total=total), progress=progress)
    summary = summarize(run["rows"], run["statuses"], rubble_at=rubble_at, turn_at=turn_at,
                        tolerance=scenario.move.position_tolerance, cell_at=run["spec"].cell_at)
    summary["sim_time_s"] = run["sim_time_s"]
    summary["wall_time_s"] = run["wall_time_s"]
    summary["real_time_factor"] = run["sim_time_s"] / run["wall_time_s"]
    write_text(out_dir / "error_convergence.csv", csv_text(run["rows"]))
    speeds = scenario.move.speeds()
    plot(run["rows"], out_dir / "error_convergence.png", rubble_at=rubble_at, turn_at=turn_at,
         bound=summary["bound_m"],
         title=f"Figure 13: wheel speeds {speeds.forward:g} / {speeds.rotate:g} rad/s")
    summary["rows"] = run["rows"]
    summary["world"], summary["world_seed"] = scenario.world, scenario.world_seed
    summary["forward_speed"], summary["rotate_speed"] = speeds.forward, speeds.rotate
    summary["end_cell"] = run["spec"].cell_at(run["rows"][-1]["true_x"],
                                              run["rows"][-1]["true_y"])
    return summary


def print_summary(s: dict, label: str = "") -> None:
    print(f"{label}world {s['world']} (rubble seed {s['world_seed']}), wheel speeds "
          f"{s['forward_speed']:g} / {s['rotate_speed']:g} rad/s")
    print(f"{label}movements: {s['movements']}, simulated {s['sim_time_s']:.1f} s in "
          f"{s['wall_time_s']:.1f} s wall (real-time factor {s['real_time_factor']:.1f}); "
          f"stuck {s['stuck_movements']} {s['stuck_at']}, unfinished "
          f"{s['unfinished_movements']}, ended off "
          f"their target cell {s['off_cell_movements']}")
    print(f"{label}flat floor (1-{RUBBLE_MOVEMENT - 1}): mean position error "
          f"{100 * s['flat_mean_position_error_m']:.2f} cm, max "
          f"{100 * s['flat_max_position_error_m']:.2f} cm, mean heading error "
          f"{math.degrees(s['flat_mean_heading_error_rad']):.2f} deg; bound "
          f"{100 * s['bound_m']:.2f} cm")
    print(f"{label}rubble: peak {100 * s['rubble_peak_position_error_m']:.2f} cm at movement "
          f"{s['rubble_peak_movement']}, back below the bound after "
          f"{s['rubble_recovery_movements']} movements")
    print(f"{label}turn: peak {100 * s['turn_peak_position_error_m']:.2f} cm, back below the "
          f"bound after {s['turn_recovery_movements']} movements; final error "
          f"{100 * s['final_position_error_m']:.2f} cm at cell {s['end_cell']}")


def report_markdown(summaries: list[dict]) -> str:
    """The ``--report`` body: one row per run (wheel speed) of :func:`experiment`'s summary,
    errors in cm and deg, simulated time only (no wall time: the report repeats exactly)."""
    header = ("wheel speeds (rad/s)", "rubble seed", "movements", "stuck",
              "flat mean error (cm)", "bound (cm)", "rubble peak (cm, movement)",
              "back below bound after", "turn peak (cm)", "back below bound after",
              "max heading error (deg)", "final error (cm)", "simulated (s)")
    rows = [(f"{s['forward_speed']:g} / {s['rotate_speed']:g}", s["world_seed"],
             s["movements"], s["stuck_movements"],
             f"{100 * s['flat_mean_position_error_m']:.2f}", f"{100 * s['bound_m']:.2f}",
             f"{100 * s['rubble_peak_position_error_m']:.2f} ({s['rubble_peak_movement']})",
             s["rubble_recovery_movements"], f"{100 * s['turn_peak_position_error_m']:.2f}",
             s["turn_recovery_movements"], f"{math.degrees(s['max_heading_error_rad']):.2f}",
             f"{100 * s['final_position_error_m']:.2f}", f"{s['sim_time_s']:.1f}")
            for s in summaries]
    return (f"{NUM_MOVEMENTS} movements, rubble entered at movement {RUBBLE_MOVEMENT}, right "
            f"turn at {TURN_MOVEMENT}; errors of the ground-truth pose against each "
            f"movement's target.\n\n" + markdown_table(header, rows) + "\n")


def _write_report(path: Path | None, summaries: list[dict], argv) -> None:
    if path is not None:
        write_report(path, title="Figure 13: error self-correction after rubble",
                     body=report_markdown(summaries), script=__file__, argv=argv)


@user_errors
def main(argv=None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED, quiet=True)])
    parser.add_argument("--speeds", default="",
                        help="comma-separated wheel speeds (rad/s) to compare, e.g. 0.3,1.5,3")
    parser.add_argument("--scenario", default="Fig13",
                        help="scenario name in diagrams/scenarios.yaml (Fig13Thesis uses "
                             "Table 4's 0.3 rad/s)")
    parser.add_argument("--scenario-text", default="{}",
                        help="YAML overrides of the scenario, e.g. '{random_seed: 3}'")
    parser.add_argument("--report", type=Path,
                        help="also write the summary as stamped Markdown (docs/results/NAME.md)")
    args = parser.parse_args(argv)
    check_outputs(args)
    base = load_scenario(scenario_name=args.scenario, scenario_text=args.scenario_text,
                         text_source="--scenario-text")
    if not args.speeds:
        s = experiment(base, args.out, progress=not args.quiet)
        print_summary(s)
        _write_report(args.report, [s], argv)
        print(f"wrote {args.out / 'error_convergence.csv'} and "
              f"{args.out / 'error_convergence.png'}")
        return 0
    try:
        speeds = [float(v) for v in args.speeds.split(",") if v.strip()]
    except ValueError:
        parser.error(f"--speeds must be comma-separated numbers, got {args.speeds!r}")
    if not speeds or any(v <= 0 for v in speeds):
        parser.error("--speeds needs at least one positive wheel speed (rad/s)")
    table = io.StringIO()
    writer = csv.writer(table, lineterminator="\n")
    writer.writerow(SPEED_COLUMNS)
    summaries = []
    for v in speeds:
        scenario = load_typed(
            base, data=f"{{move: {{forward_speed: {v!r}, rotate_speed: {v!r}}}}}")
        s = experiment(scenario, args.out / f"speed_{v:g}", progress=not args.quiet)
        print_summary(s, label=f"[{v:g} rad/s] ")
        summaries.append(s)
        writer.writerow([v, s["flat_mean_position_error_m"], s["rubble_peak_position_error_m"],
                         s["max_position_error_m"],
                         s["final_position_error_m"], s["flat_mean_heading_error_rad"],
                         s["max_heading_error_rad"], s["rubble_recovery_movements"],
                         s["stuck_movements"], s["sim_time_s"], s["wall_time_s"]])
    write_text(args.out / "error_vs_speed.csv", table.getvalue())
    _write_report(args.report, summaries, argv)
    print(table.getvalue(), end="")
    print(f"wrote {args.out / 'error_vs_speed.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
