"""Table 7 of the thesis, with MAXQ-driven 3D missions beside the teleoperated runs.

    python scripts/table7.py --out out/table7                 # Worlds 1-4, three configurations
    python scripts/table7.py --worlds world3 --configs 1-auto --out out/t7_w3
    python scripts/table7.py --worlds world3 world4 --configs 1-auto 3-auto --seeds 0 1 2 3 \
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

Missions run ``--jobs`` at a time in separate processes (2 on this 2-core machine).

Measured (2026-12-22, the shipped policy, ``python scripts/table7.py --worlds world3 world4
--configs 1-auto 3-auto --seeds 0 1 2 3 4 5 6 7 --jobs 2 --out DIR``; the time to the thesis's
coverage, 93.8 % on World 3 and 92.5 % on World 4; teleoperated 920 s and 1226 s), with the
re-centring: a task's move or SCAN by a robot pushed more than 0.12 m off its cell's centre
(across the move's line) is preceded by the move controller's CENTRE
(``MaxqExecutiveConfig.centre_offset``):

======  ==================  ==================  =====  ==================  ==================  =====
seed    World 3, one robot  World 3, three      ratio  World 4, one robot  World 4, three      ratio
======  ==================  ==================  =====  ==================  ==================  =====
0       362 s               181 s               0.50   536 s               230 s               0.43
1       375 s               153 s               0.41   651 s               232 s               0.36
2       415 s               153 s               0.37   612 s               293 s               0.48
3       400 s               157 s               0.39   644 s               280 s               0.43
4       359 s               155 s               0.43   560 s               248 s               0.44
5       369 s               155 s               0.42   614 s               240 s               0.39
6       370 s               155 s               0.42   521 s               238 s               0.46
7       356 s               154 s               0.43   683 s               248 s               0.36
======  ==================  ==================  =====  ==================  ==================  =====

The ratio is at most half at all 16 world-seeds: World 3 mean 0.42 (largest 0.50, seed 0),
World 4 mean 0.42 (largest 0.48). Every mission explored 100 % (World 3 one robot 98.8 % at
seed 5), found 3 of 3 victims and tagged nothing false. CENTRE ran 0-2 times a mission, only on
World 4 (World 3's times are those of the rules before it, below), 6-7 s each; 2 of 11 ended
STUCK. What it changed: World 4 seed 0's team took 230 s against 280, because its robot 1 no
longer catches the post of the south-west office's door (it began that move west 0.23 m south
of its row's centre line, stopped 0.22 m short of (10, 2)'s centre, half in the door, and the
sweep from there left (10, 1) and (9, 2) unseen, whose only observation spot was its own cell,
so it gave the office up). The other seeds moved both ways, as under any rule: World 4's three
robots took 2009 s over seeds 0-7 as before, and 293 / 276 / 261 / 291 / 232 / 291 / 249 / 254
s over seeds 8-15, 2147 s against 2124 (4156 against 4133 over sixteen seeds); one robot took
536 s at seed 0 against 486, 651 s at seed 1 against 685, and the same elsewhere. So the rule
removes a failure; it does not save time on average.

On the missions' time to their end (every robot's map done) instead, the same runs give World
4 at most half at 8 of 8 seeds (0.36-0.47) and World 3 at 6 of 8: seed 0 212 / 380 s (0.56),
seed 5 210 / 390 s (0.54). At World 3 seed 5 the team's maps had no frontier left from 172 s;
the last 38 s went to one open victim candidate at (5, 8), a weak report from afar that the
task keeps as a target until it is identified from a cell next to it, and that robot 3, going
round a blocked move with a SCAN at each cell, dismissed at about 204 s (a probe of the
executive's commands, 2026-12-22).

Tried on 2026-12-22 and not merged: a move that stopped (STUCK) inside its target cell but
more than 0.15 m short of its centre drives back and makes the move again (World 4 seed 0's
team 256 s: the second try at that door stopped short too; with CENTRE no move stopped short);
``standby_poll_s`` 2 s instead of 5, alone (sixteen World 4 seeds, three robots, 4222 s against
4133: seed 0 229 s, but seed 6 497 s, the trap of the 1 s poll below) and with CENTRE (4156 s:
seed 6 270 s, no trap, seeds 0-7 237 / 286 / 259 / 280 / 240 / 240 / 270 / 248 s, 2060 s
against CENTRE's 2009).

Before the re-centring (2026-12-21, ``--jobs 1 --seed S``), at the 10 ms plant step of that day
(``diagrams.scenario``), with its two rules: a SCAN whose turn to the sweep's start jams sweeps
from there (``systems.move_controller``), and a move waits while a teammate drives into the
same cell (``systems.maxq_executive``), at seeds 0-7: World 3 the same as above; World 4 one
robot 486 / 685 / 612 / 644 / 560 / 614 / 521 / 683 s, three robots 280 / 222 / 293 / 266 /
232 / 236 / 232 / 248 s (ratios 0.58 / 0.32 / 0.48 / 0.41 / 0.41 / 0.38 / 0.45 / 0.36).
(Seeds 4-7 the same night, same code.) Over the eight seeds the ratio is at most half at 15 of
16 world-seeds: World 3 mean 0.42 (largest 0.50), World 4 mean 0.42 (largest 0.58, seed 0,
where one robot is fastest). Tried and dropped the same night: letting a claim made knowingly
on a teammate's sub-scene (every one was held) hold against the crossed-claims rule. World 4
seed 0's team took 260 s instead of 280, but the eight World 4 seeds together 2091 s against
2009 (World 3 seeds 0-3: 646 against 644). Also dropped: two SCAN sweeps side by side without
the turning clearance (a +-10 deg sweep reaches 0.28 m from the robot's centre, so two at
0.58 m or more swept at once): seed 0 231 s, but seeds 3 and 7 316 and 314 s, the eight
together 2135 s, with more collisions (106 at seed 7 against 58): sweeps that start together
still touch.

Tried and dropped on 2026-12-22 (World 4, three robots, seeds 0-7, against the 2009 s above):
teammates' cells passable in the plans at 10 flat moves each instead of impassable (410 / 323 /
405 / 410 / 256 / 273 / 270 / 288 s, 2635 s; 132 collisions at seed 0 against 60); a sub-scene
ranked 4 flat moves farther for every sub-scene next to it that a teammate holds (spreading
out, as Burgard et al.'s utility discount does: 302 / 281 / 255 / 232 / 295 / 231 / 234 / 290
s, 2120 s); and ``reclaim_margin`` 2 instead of 0 (277 / 222 / 262 / 266 / 232 / 235 / 219 /
283 s, 1996 s: within the seeds' spread, and seed 0 still 0.57).

Also measured on 2026-12-22 (branches ``trapped`` and ``trapped-only``, with their tests): the
executive's ``standby_poll_s`` 1 s instead of 5 (a robot with nothing reachable looks again
sooner; World 4 seed 0's robot 3, boxed in at the start, stood by just as its teammates made
way and looked again only 5 s later) gave 229 / 236 / 253 / 266 / 233 / 236 / 497 / 248 s at
seeds 0-7: seed 0 at 0.47, seed 2 253 s against 293, seeds 3, 5 and 7 the same, seeds 1 and 4
14 s and 1 s slower, but at seed 6 two robots were trapped for minutes, holding their claims:
robot 2 on the ramp cell (5, 8), walled in north, east and south in its map, its turns stalling
between -77 and -109 deg (the controller's STUCK at least twelve times in a row, no recovery
drive free: the only way out, west, needs a turn; told to the task as ROTATED, 43 ROTATE_BACK
and 36 ROTATE_FRONT in all), robot 3 in the start office's north door, 0.32 m south of (8, 4)'s
centre, yawed 34 deg (65 ROTATE_RIGHT, 28 ROTATE_LEFT). Telling the task such a turn failed (a
hard turn) did not free robot 2. With a trap rule added (in a team, a robot whose primitives
finished STUCK 8 times in a row while a teammate explores is told stuck, so its mission ends)
and the claims of robots out of the mission (fallen, or stuck autonomously) free for their
teammates, seed 6 took 488 s (robot 1 explored the rest alone), seeds 0-7 2189 s against
2009, seeds 8-15 272 / 290 / 242 / 272 / 232 / 256 / 239 / 237 s, 2040 s against main's 329 /
254 / 236 / 291 / 232 / 256 / 283 / 243 s, 2124 s: 4229 s over sixteen seeds against 4133, one
trap against none, and seed 6's ratio 0.94. The trap rule and free claims alone (poll 5 s):
seeds 0-15 as main except seeds 8 and 11 (332 and 303 s against 329 and 291, where a robot of
main's was incapacitated), 4148 s against 4133. Neither is merged. What the faster poll needs
first: robots that do not get trapped (robot 3's turn east at (8, 4)'s centre, at 56 s, ended
0.2 m south in the door's mouth and the turns after it pushed it in; a ramp cell its map walls
in on three sides).

At the former 5 ms step (same day, same rules): World 3 372 / 356 / 356 / 371 s for one robot and
178 / 174 / 155 / 158 s for three; World 4 495 / 683 / 556 / 558 s and 282 / 232 / 276 / 234 s.
World 4 seed 0's three robots are still above half (0.58): robot 3 spends its first 100 s in
and around the start office, claiming the south-west office, then the one north of the start
(yielded at its door, at 54 s, to robot 2's earlier claim), then the south-west office again
(robot 1 had given it up a moment before); that office was explored by 77 s, and robot 3 turned
north again.

Before the two rules (5 ms step, same day): World 3 three robots 233 / 183 / 185 / 190 s
(0.51-0.63), World 4 670 / 683 / 556 / 558 s for one robot and 282 / 232 / 376 / 234 s for three.
World 3 seed 0's 233 s: robot 1, nose-up on the rubble at (7, 1), could not turn to its sweep's
start, so its SCAN read nothing and the task gave the south-west office up; robot 3 crossed the map
to finish it while the north-west office waited until 190 s. World 4 seed 2's 376 s (342 s with the
sweep rule): robots 1 and 2, commanded half a second apart into one free cell below the start
office's north door, wedged there for 90 s, and robot 2 stood in the door to the end. World 4 seed
0's 0.57 is left: the sweep rule sped up the single robot (670 to 495 s) but not the team, whose
third robot failed twice to pass that door (50-80 s) and whose last office (north-east) was reached
by a robot 10 rows away.

Before the re-centring, one robot explored 100 % of both worlds at every seed, found every
victim, tagged nothing false, and beat the teleoperated times by far; so did three robots, in at
most half its time except on World 4 at seed 0. Before the hard turns (2026-12-16, far walls):
World 3 three robots 197 s at seeds 0-2 (0.53-0.55) and never at seed 3 (90.1 %): the third
robot looped from about 90 s to 200 s on the rubble at (6, 7), where its turn east failed, the
executive drove it out south and the task sent it back north every 14 s (the team explored with
two), and at seed 3 it then drove into the hole at (7, 8) and flipped, and the north-west office
was left unreached. Now it goes round and enters the rubble along the row; at seed 0 the team's
routes then differ and take longer (233 s). World 4, one robot, 840 / 645 s at seeds 1 / 3
before (the other seeds the same). On World 1 and World 2 (seed 0, 2026-12-16) one robot is
slower than the teleoperator (100 % in 511 s and 656 s against 432 s and 526 s: open floor that
a person crosses at a glance, swept cell by cell by the robot); three robots take 246 s and 275
s. Real-time factor 11-14 for one robot with two missions running at once, about 4 for three, on
the machine of 2026-12-16; about a third of that on 2026-12-21's (``scripts/benchmark.py``
prints a machine reference).
"""

import csv
import io
import json
import os
import sys
from pathlib import Path

from diagrams.cli import REQUIRED, common, make_parser, positive_float
from diagrams.mission_batch import run_jobs, write_atomic
from diagrams.mission_runner import DEFAULT_POLICY, MissionOptions, mission_scenario, run_mission
from diagrams.scenario import load_scenario
from systems.mission_monitor import read_timeseries

# Thesis Table 7: teleoperated time (s) and explored fraction per world (each fraction is one of
# mission_runner.COVERAGE_MARKS, whose times every mission reports).
THESIS_TELEOP = {"world1": (432.0, 1.0), "world2": (526.0, 1.0), "world3": (920.0, 0.938),
                 "world4": (1226.0, 0.925)}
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
    m = result.metrics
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
    text = io.StringIO()
    w = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_atomic(out / "table7.csv", text.getvalue())
    lines = ["| world | config | explored % | mission time (s) | time to thesis coverage (s) | "
             "thesis teleop (s, %) | beats teleop | victims | false tags | collisions | "
             "human requests | RTF |", "|" + "---|" * 12]
    for r in rows:
        lines.append(
            f"| {r['world']} | {r['config']} | {r['explored_pct']} | {r['sim_time_s']}"
            f"{'' if r['finished'] else ' (limit)'} | {r['time_to_thesis_coverage_s']} | "
            f"{r['thesis_teleop_time_s']}, {r['thesis_coverage_pct']} | {r['beats_teleop']} | "
            f"{r['victims_found']}/{r['victims_total']} | {r['false_tags']} | {r['collisions']} "
            f"| {r['human_requests']} | {r['real_time_factor']} |")
    write_atomic(out / "table7.md", "\n".join(lines) + "\n")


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


def write_seed_summary(rows: list[dict], out: Path, *, bound: float = 0.5) -> None:
    """``DIR/table7_seeds.csv`` and ``.md``: every row's time to the thesis's coverage per
    world and seed, and the team ratios of :func:`team_ratios` with their mean, largest value
    and how many are at most ``bound``."""
    configs = [c for c in CONFIGS if any(r["config"] == c for r in rows)]
    ratios = {(x["world"], x["seed"]): x["ratio"] for x in team_ratios(rows)}
    times = _coverage_times(rows)
    keys = sorted({(r["world"], r["seed"]) for r in rows})
    fields = ["world", "seed"] + [f"{c}_s" for c in configs] + ["ratio"]
    table = [dict(zip(fields, [w, s] + [times.get((w, s, c)) for c in configs]
                      + [ratios.get((w, s))])) for w, s in keys]
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    writer.writerows(table)
    write_atomic(out / "table7_seeds.csv", text.getvalue())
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
    write_atomic(out / "table7_seeds.md", "\n".join(lines) + "\n")


def plot(rows: list[dict], out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    worlds = sorted({r["world"] for r in rows})
    fig, axes = plt.subplots(1, len(worlds), figsize=(4 * len(worlds), 3.2), squeeze=False)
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
    tmp = out / "table7_explored.tmp.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)
    return path


def main(argv=None) -> int:
    p = make_parser(__doc__, parents=[common(world=list(THESIS_TELEOP), worlds=True, seeds=[0],
                                             out=REQUIRED, quiet=True, jobs=2)])
    p.add_argument("--configs", nargs="+", default=list(CONFIGS), choices=list(CONFIGS),
                   help="Table 7 configurations (robots-mode; scenarios Table7_* of "
                        "diagrams/scenarios.yaml)")
    p.add_argument("--policy", type=Path, default=DEFAULT_POLICY,
                   help="policy file of scripts/train_maxq.py")
    p.add_argument("--max-sim-time", type=positive_float, default=2500.0, metavar="T",
                   help="time limit per mission (simulated seconds)")
    args = p.parse_args(argv)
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

    ordered = run_jobs(run_one, [(w, c, args.policy, s, args.max_sim_time, folders[s])
                                 for w, c, s in jobs], jobs=args.jobs, desc="table 7",
                       progress=not args.quiet, on_result=partial)
    tables(ordered)
    wrote = []
    for s, folder in folders.items():
        plot([r for r in ordered if r["seed"] == s], folder)
        print((folder / "table7.md").read_text())
        wrote += [str(folder / n) for n in ("table7.csv", "table7.md", "table7_explored.png")]
    if many:
        print((args.out / "table7_seeds.md").read_text())
        wrote += [str(args.out / n) for n in ("table7_seeds.csv", "table7_seeds.md")]
    print(json.dumps({"wrote": wrote}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
