"""Table 7 of the thesis, with MAXQ-driven 3D missions beside the teleoperated runs.

    python scripts/table7.py --out out/table7                 # Worlds 1-4, three configurations
    python scripts/table7.py --world world3 --configs 1-auto --out out/t7_w3
    python scripts/table7.py --world world3 world4 --configs 1-auto 3-auto --seeds 0-3 \
        --out out/t7_seeds                                     # the team ratio over four seeds

Runs every world of ``--worlds`` in every configuration of ``--configs``: ``1-auto`` (one robot,
autonomous), ``1-semi`` (one robot, semi-autonomous with the scripted operator) and ``3-auto``
(three robots, autonomous), with the shipped policy (``--policy``), each mission in its own
folder ``DIR/<world>_<config>/`` (``metrics.json``, ``timeseries.csv``, ``explored.png``). Writes

* ``DIR/table7.csv`` and ``DIR/table7.md``: per world and configuration the explored percentage,
  the simulated time of the mission, the time at which it reached the thesis's teleoperated
  coverage of that world, victims found / total, false tags, collisions, human requests, the
  real-time factor; beside the thesis's teleoperated time and coverage (Table 7: World 1 432 s
  100 %, World 2 526 s 100 %, World 3 920 s 93.8 %, World 4 1226 s 92.5 %) and whether the run
  beat it (reached that coverage in less time);
* ``DIR/table7_explored.png``: explored percentage over simulated time, one panel per world.

With several ``--seeds`` (the noise seeds of the sensors and the learner's exploration; the
worlds are the same), each seed's missions and tables go to ``DIR/s<seed>/`` as above, and
``DIR/table7_seeds.csv`` / ``.md`` give per world and seed the time to the thesis's coverage of
every configuration and, where both ran, the three robots' time over the one autonomous
robot's (issue 6: at most one half), with the mean and the largest ratio per world. A mission
that never reached the coverage makes its ratio blank (and the summary counts it).

Missions run ``--jobs`` at a time in separate processes (2 on a 2-core machine), or as Ray
tasks (``--backend ray [--ray-address ADDR]``); ``--timeout``, ``--shard K/N`` and ``--resume``
(rerun only the missions ``DIR/batch_state.json`` does not record as done) as in
:mod:`diagrams.mission_batch`. A failed mission is left out of the tables.
``--summarize-only`` runs nothing and rebuilds the tables from the missions' ``metrics.json``
already under ``--out``; ``--report FILE.md`` also writes the tables (without the real-time
factor, a wall-time figure) as stamped Markdown, as ``docs/results/table7.md`` is. Earlier
measurements: ``docs/results/recorded/table7.md``; the rules they led to: ``docs/decisions/``.
"""

import json
import sys
from pathlib import Path

from matplotlib.figure import Figure

from diagrams.cli import REQUIRED, common, make_parser, positive_float, user_errors
from diagrams.preflight import check_outputs, check_policy, check_worlds
from diagrams.mission_batch import batch_options, run_jobs
from diagrams.mission_runner import DEFAULT_POLICY, MissionOptions, mission_scenario, run_mission
from diagrams.results_report import write_report
from diagrams.scenario import load_scenario
from diagrams.scene_eval import THESIS_TELEOP
from diagrams.shipped_file import shipped
from fileio import atomic_path, write_csv, write_text
from systems.mission_monitor import read_timeseries

CONFIGS = {"1-auto": (1, "autonomous"), "1-semi": (1, "semi-autonomous"),
           "3-auto": (3, "autonomous")}
# Each configuration's named scenario in diagrams/scenarios.yaml.
SCENARIOS = {"1-auto": "Table7_1auto", "1-semi": "Table7_1semi", "3-auto": "Table7_3auto"}
COLUMNS = ("world", "config", "seed", "robots", "mode", "explored_pct", "sim_time_s", "finished",
           "time_to_thesis_coverage_s", "thesis_teleop_time_s", "thesis_coverage_pct",
           "beats_teleop", "victims_found", "victims_total", "false_tags", "collisions",
           "incapacitations", "human_requests", "real_time_factor")


def run_one(world: str, config: str, policy, seed: int, max_sim_time: float, out: Path) -> dict:
    robots, mode = CONFIGS[config]
    folder = out / f"{world}_{config}"
    scenario = mission_scenario(load_scenario(scenario_name=SCENARIOS[config]), world=world,
                                seed=seed, max_sim_time=max_sim_time)
    result = run_mission(MissionOptions(scenario=scenario, policy=policy, out=folder,
                                        progress=False))
    return table_row(world, config, seed, result.metrics)


def load_row(world: str, config: str, seed: int, out: Path) -> dict | None:
    """The row of a mission already written under ``out`` (its ``<world>_<config>/metrics.json``),
    None if there is none: ``--summarize-only`` rebuilds the tables from these."""
    path = out / f"{world}_{config}" / "metrics.json"
    return table_row(world, config, seed, json.loads(path.read_text())) if path.is_file() else None


def table_row(world: str, config: str, seed: int, m: dict) -> dict:
    """A row of :data:`COLUMNS` from a mission's metrics (``metrics.json``)."""
    robots, mode = CONFIGS[config]
    teleop_t, teleop_f = THESIS_TELEOP.get(world, (None, None))
    reach = (m["time_to_coverage_s"][f"{teleop_f:g}"] if teleop_f is not None else None)
    return {"world": world, "config": config, "seed": seed, "robots": robots, "mode": mode,
            "explored_pct": round(100 * m["explored_fraction"], 1),
            "sim_time_s": round(m["sim_time_s"], 1), "finished": m["finished"],
            "time_to_thesis_coverage_s": reach, "thesis_teleop_time_s": teleop_t,
            "thesis_coverage_pct": None if teleop_f is None else round(100 * teleop_f, 1),
            "beats_teleop": (reach is not None and teleop_t is not None and reach < teleop_t),
            "victims_found": m["victims_found"], "victims_total": m["victims_total"],
            "false_tags": m["false_tags"], "collisions": m["collisions"],
            "incapacitations": m["incapacitations"], "human_requests": m["human_requests"],
            "real_time_factor": round(m["real_time_factor"], 2)}


def write_table(rows: list[dict], out: Path) -> None:
    write_csv(out / "table7.csv", rows, COLUMNS)
    write_text(out / "table7.md", table_markdown(rows))


def table_markdown(rows: list[dict], *, real_time_factor: bool = True) -> str:
    """``table7.md``: one line per mission; without the real-time factor (a wall-time figure)
    for ``--report``, whose text repeats exactly."""
    lines = ["| world | config | explored % | mission time (s) | time to thesis coverage (s) | "
             "thesis teleop (s, %) | beats teleop | victims | false tags | collisions | "
             "human requests |" + (" RTF |" if real_time_factor else ""),
             "|" + "---|" * (12 if real_time_factor else 11)]
    for r in rows:
        lines.append(
            f"| {r['world']} | {r['config']} | {r['explored_pct']} | {r['sim_time_s']}"
            f"{'' if r['finished'] else ' (limit)'} | {r['time_to_thesis_coverage_s']} | "
            f"{r['thesis_teleop_time_s']}, {r['thesis_coverage_pct']} | {r['beats_teleop']} | "
            f"{r['victims_found']}/{r['victims_total']} | {r['false_tags']} | {r['collisions']} "
            f"| {r['human_requests']} |" + (f" {r['real_time_factor']} |" if real_time_factor
                                             else ""))
    return "\n".join(lines) + "\n"


def report_markdown(rows: list[dict]) -> str:
    """The ``--report`` body: the table of every seed (no real-time factor), then, with several
    seeds, the team ratios of ``table7_seeds.md``."""
    seeds = sorted({r["seed"] for r in rows})
    parts = []
    for s in seeds:
        parts += [f"Seed {s}:", "", table_markdown([r for r in rows if r["seed"] == s],
                                                   real_time_factor=False)]
    if len(seeds) > 1:
        parts.append(seed_summary_markdown(rows))
    return "\n".join(parts)


def _coverage_times(rows: list[dict]) -> dict:
    """(world, seed, config) -> time to the thesis's coverage (s, None if never reached)."""
    return {(r["world"], r["seed"], r["config"]): r["time_to_thesis_coverage_s"] for r in rows}


def team_ratios(rows: list[dict], team: str = "3-auto", one: str = "1-auto") -> list[dict]:
    """Per (world, seed) with both configurations: their times to the thesis's coverage and
    ``ratio`` = team / one (None where either never reached it), in world and seed order."""
    times = _coverage_times(rows)
    out = []
    for world, seed in sorted({(w, s) for w, s, c in times if c == team}):
        if (world, seed, one) not in times:
            continue
        t_team, t_one = times[(world, seed, team)], times[(world, seed, one)]
        ratio = None if t_team is None or not t_one else round(t_team / t_one, 3)
        out.append({"world": world, "seed": seed, f"{one}_s": t_one, f"{team}_s": t_team,
                    "ratio": ratio})
    return out


def _seed_table(rows: list[dict]) -> tuple[list, list, list, dict]:
    """(configurations present, fields, one dict per world and seed, team ratios)."""
    configs = [c for c in CONFIGS if any(r["config"] == c for r in rows)]
    ratios = {(x["world"], x["seed"]): x["ratio"] for x in team_ratios(rows)}
    times = _coverage_times(rows)
    keys = sorted({(r["world"], r["seed"]) for r in rows})
    fields = ["world", "seed"] + [f"{c}_s" for c in configs] + ["ratio"]
    table = [dict(zip(fields, [w, s] + [times.get((w, s, c)) for c in configs]
                      + [ratios.get((w, s))])) for w, s in keys]
    return configs, fields, table, ratios


def write_seed_summary(rows: list[dict], out: Path, *, bound: float = 0.5) -> None:
    """``DIR/table7_seeds.csv`` and ``.md``: every row's time to the thesis's coverage per
    world and seed, and the team ratios of :func:`team_ratios` with their mean, largest value
    and how many are at most ``bound``."""
    _, fields, table, _ = _seed_table(rows)
    write_csv(out / "table7_seeds.csv", table, fields)
    write_text(out / "table7_seeds.md", seed_summary_markdown(rows, bound=bound))


def seed_summary_markdown(rows: list[dict], *, bound: float = 0.5) -> str:
    """``table7_seeds.md`` (see :func:`write_seed_summary`)."""
    _, fields, table, ratios = _seed_table(rows)
    lines = ["Time to the thesis's coverage (simulated s) per seed; ratio = 3-auto / 1-auto.", "",
             "| " + " | ".join(fields) + " |", "|" + "---|" * len(fields)]
    lines += ["| " + " | ".join("" if row[f] is None else str(row[f]) for f in fields) + " |"
              for row in table]
    lines.append("")
    for world in sorted({w for w, _ in ratios}):
        values = [ratios[(w, s)] for w, s in sorted(ratios) if w == world]
        known = [v for v in values if v is not None]
        if not known:
            lines.append(f"- {world}: no seed where both configurations reached the coverage")
            continue
        lines.append(f"- {world}: ratio mean {sum(known) / len(known):.3f}, largest "
                     f"{max(known):.3f}; at most {bound:g} at {sum(v <= bound for v in known)} "
                     f"of {len(values)} seeds"
                     + (f" ({len(values) - len(known)} without a time)"
                        if len(known) < len(values) else ""))
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], out: Path) -> Path:
    worlds = sorted({r["world"] for r in rows})
    fig = Figure(figsize=(4 * len(worlds), 3.2))  # no pyplot: no backend, no figure registry
    axes = fig.subplots(1, len(worlds), squeeze=False)
    for ax, world in zip(axes[0], worlds):
        for r in rows:
            if r["world"] != world:
                continue
            s = read_timeseries(out / f"{world}_{r['config']}" / "timeseries.csv")
            ax.plot(s["time_s"], 100 * s["explored_fraction"], label=r["config"])
        if world in THESIS_TELEOP:
            t, f = THESIS_TELEOP[world]
            ax.plot([t], [100 * f], "k*", ms=10, label="thesis teleop")
        ax.set_title(world)
        ax.set_xlabel("simulated time (s)")
        ax.set_ylim(0, 102)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("explored (%)")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    path = out / "table7_explored.png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path


@user_errors
def main(argv=None) -> int:
    p = make_parser(__doc__, parents=[common(world=list(THESIS_TELEOP), worlds=True, seeds=[0],
                                             out=REQUIRED, quiet=True, jobs=2, batch=True)])
    p.add_argument("--configs", nargs="+", default=list(CONFIGS), choices=list(CONFIGS),
                   help="Table 7 configurations (robots-mode; scenarios Table7_* of "
                        "diagrams/scenarios.yaml)")
    p.add_argument("--policy", type=Path, default=DEFAULT_POLICY,
                   help="policy file of scripts/train_maxq.py")
    p.add_argument("--max-sim-time", type=positive_float, default=2500.0, metavar="T",
                   help="time limit per mission (simulated seconds)")
    p.add_argument("--summarize-only", action="store_true",
                   help="run nothing: rebuild the tables from the missions already in --out")
    p.add_argument("--report", type=Path,
                   help="also write the tables as stamped Markdown (docs/results/NAME.md)")
    args = p.parse_args(argv)
    check_outputs(args)
    if not args.summarize_only:
        check_policy(args.policy, "maxq", "--policy")
        check_worlds(args.world, robots=max(CONFIGS[c][0] for c in args.configs))
    many = len(args.seeds) > 1
    folders = {s: args.out / f"s{s}" if many else args.out for s in args.seeds}
    for folder in folders.values():
        folder.mkdir(parents=True, exist_ok=True)
    jobs = [(w, c, s) for s in args.seeds for w in args.world for c in args.configs]
    done = {}

    def tables(rows):
        for s, folder in folders.items():
            mine = [r for r in rows if r["seed"] == s]
            if mine:
                write_table(mine, folder)
        if many:
            write_seed_summary(rows, args.out)

    def partial(i, row):  # a batch cut short keeps the rows it measured
        done[i] = row
        tables([done[j] for j in sorted(done)])

    if args.summarize_only:
        ordered = [r for r in (load_row(w, c, s, folders[s]) for w, c, s in jobs) if r]
        if not ordered:
            p.error(f"--summarize-only: no mission metrics.json under {args.out}")
    else:
        policy = shipped(args.policy)  # the policy travels with each mission, as bytes
        results = run_jobs(run_one, [(w, c, policy, s, args.max_sim_time, folders[s])
                                     for w, c, s in jobs], jobs=args.jobs, desc="table 7",
                           progress=not args.quiet, on_result=partial,
                           batch=batch_options(args, args.out), out_arg=5,
                           keys=[f"{w}/{c}/s{s}" for w, c, s in jobs])
        ordered = [r for r in results if r is not None]  # failed or in another --shard: None
    tables(ordered)
    if args.report:
        write_report(args.report, title="Table 7: MAXQ-driven 3D missions beside the "
                     "teleoperated runs", body=report_markdown(ordered), script=__file__,
                     argv=argv)
    wrote = []
    for s, folder in folders.items():
        mine = [r for r in ordered if r["seed"] == s]
        if not mine:  # every mission of the seed failed, or lies in another --shard
            continue
        plot(mine, folder)
        print((folder / "table7.md").read_text())
        wrote += [str(folder / n) for n in ("table7.csv", "table7.md", "table7_explored.png")]
    if many:
        print((args.out / "table7_seeds.md").read_text())
        wrote += [str(args.out / n) for n in ("table7_seeds.csv", "table7_seeds.md")]
    print(json.dumps({"wrote": wrote}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
