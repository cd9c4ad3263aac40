"""The four experiments of the thesis's section 6.1, as MAXQ-driven 3D missions.

    python scripts/experiments.py --out out/experiments          # 2 jobs, seeds 0-7: 96 missions
    python scripts/experiments.py --out out/quick --seeds 0      # one seed: 12 missions, a look

Section 6.1 lists four tests of MAXQ HRL in USARSim:

1. ``1-auto-struct``: one robot, autonomous, in structured worlds;
2. ``1-semi-unstruct``: one robot, semi-autonomous (human assistance), in unstructured worlds;
3. ``3-auto-struct``: a team of three robots, autonomous, in structured worlds;
4. ``3-semi-unstruct``: the team, semi-autonomous, in unstructured worlds.

Structured / unstructured: the thesis's footnote 15 says "structured environments have little to
no obstacles". Of Table 3's worlds, World 1 (open hall) and World 2 (rooms with doors) have walls
only: they are the structured worlds (``--worlds-structured``, default ``world1 world2``). World 3
and World 4 hold rubble, holes, a ramp, furniture, victims and decoys: the unstructured worlds
(``--worlds-unstructured``, default ``world3 world4``). In semi-autonomous missions the scripted
:class:`systems.human_operator.HumanOperator` stands in for the person: the executive requests
Human Control, the operator answers after a delay, drives a few cells and hands the robot back.

Experiments 1-4 alone change two things at once (world kind and control mode, or team size and
world kind), so the script also runs the two matching control configurations:

* ``1-auto-unstruct``: one robot, autonomous, in the unstructured worlds;
* ``3-auto-unstruct``: the team, autonomous, in the unstructured worlds.

and checks the claims of issue 7 on like-for-like rows (same worlds, same seeds):

* semi-autonomous control explores at least as much as autonomous control, with fewer
  incapacitations: ``1-semi-unstruct`` vs ``1-auto-unstruct`` and ``3-semi-unstruct`` vs
  ``3-auto-unstruct``. It holds when, in both pairs, semi-autonomous control explores at least
  as much and has no more incapacitations, and it has fewer in all (the claim is about the
  control mode: a pair in which autonomous control was never incapacitated has nothing for
  the operator to cut, so it can only show that the operator adds none);
* a team finishes sooner than one robot: ``3-auto-struct`` vs ``1-auto-struct``,
  ``3-auto-unstruct`` vs ``1-auto-unstruct`` and ``3-semi-unstruct`` vs ``1-semi-unstruct``.
  A mission "finishes" when every robot's mission is over (the executive found nothing left
  it can reach, or the robot was incapacitated), not when the world is explored: a single robot
  stuck early ends its trial early. So the claim compares equal work: per world and seed, the
  simulated time the team took to explore as much as the single robot explored in its whole
  trial, against the time the single robot took to get there. It holds when the team got there
  in every pair and its mean time is lower. The mean trial times are reported beside it.

Every mission (the shipped policy ``--policy``, learning online, each seed of ``--seeds``) writes
into ``DIR/<config>/<world>_s<seed>/`` (``metrics.json``, ``timeseries.csv``, ``explored.png``).
Per configuration the section 6.1 metrics (control mode, mean trial time in simulated seconds,
mean explored fraction, mean victims identified, collisions, incapacitations, human requests
necessary / unnecessary) go to ``DIR/experiments.csv``, ``DIR/experiments.md`` and
``DIR/experiments.json`` (with ``format_version``, the per-trial rows and the claims), each
written atomically, and rewritten as each mission finishes (``settings.missions_done`` of
``settings.missions``), so a run cut short keeps what it measured; ``--summarize-only`` rebuilds
them from the missions' ``metrics.json`` without running anything, and ``--resume`` runs only
the missions that ``DIR/batch_state.json`` does not record as done (the failed and the missing
ones). The table and the claims, with their numbers, are printed.

``--report FILE.md`` also writes the table and the claims as stamped Markdown
(:mod:`diagrams.results_report`; no wall-time figure in it).

Missions run ``--jobs`` at a time in separate processes (2 on a 2-core machine), or as Ray
tasks (``--backend ray [--ray-address ADDR]``); ``--timeout`` and ``--shard K/N`` as in
:mod:`diagrams.mission_batch` (a failed mission is left out of the tables). The default is
eight seeds because the semi-autonomous claim rests on rare events
(``docs/decisions/eight-seeds-for-section-6-1.md``); the 96 missions take hours on a 2-core
machine. Earlier measurements: ``docs/results/recorded/experiments.md``.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import sys
from pathlib import Path

from diagrams.cli import REQUIRED, common, make_parser, positive_float, user_errors, world_name
from diagrams.preflight import check_outputs, check_policy, check_worlds
from diagrams.mission_batch import batch_options, run_jobs
from diagrams.mission_runner import DEFAULT_POLICY, MissionOptions, mission_scenario, run_mission
from diagrams.scenario import load_scenario
from diagrams.results_report import write_report
from diagrams.shipped_file import shipped
from fileio import write_text
from systems.mission_monitor import read_timeseries

FORMAT_VERSION = 1
STRUCTURED = ("world1", "world2")
UNSTRUCTURED = ("world3", "world4")
TEAM = 3
COVERAGE_MARK = 0.9  # the supplementary "time to 90 % explored" column


@dataclasses.dataclass(frozen=True)
class Config:
    """One configuration of the experiments: team size, control mode, world kind."""

    name: str
    robots: int
    mode: str
    kind: str  # "structured" or "unstructured"
    experiment: str  # "1".."4" for section 6.1's list, "control" for the matching runs
    scenario: str  # its named scenario in diagrams/scenarios.yaml (world set per mission)


CONFIGS = (
    Config("1-auto-struct", 1, "autonomous", "structured", "1", "Sec61_1auto_struct"),
    Config("1-semi-unstruct", 1, "semi-autonomous", "unstructured", "2", "Sec61_1semi_unstruct"),
    Config("3-auto-struct", TEAM, "autonomous", "structured", "3", "Sec61_3auto_struct"),
    Config("3-semi-unstruct", TEAM, "semi-autonomous", "unstructured", "4",
           "Sec61_3semi_unstruct"),
    Config("1-auto-unstruct", 1, "autonomous", "unstructured", "control",
           "Sec61_1auto_unstruct"),
    Config("3-auto-unstruct", TEAM, "autonomous", "unstructured", "control",
           "Sec61_3auto_unstruct"),
)
BY_NAME = {c.name: c for c in CONFIGS}
# (claim, better row, baseline row): the like-for-like comparisons of the module docstring.
SEMI_CLAIMS = (("1-semi-unstruct", "1-auto-unstruct"), ("3-semi-unstruct", "3-auto-unstruct"))
TEAM_CLAIMS = (("3-auto-struct", "1-auto-struct"), ("3-auto-unstruct", "1-auto-unstruct"),
               ("3-semi-unstruct", "1-semi-unstruct"))

TRIAL_COLUMNS = ("config", "world", "seed", "robots", "mode", "finished", "trial_time_s",
                 "explored_fraction", "victims_found", "victims_total", "false_tags",
                 "collisions", "incapacitations", "stuck_at_end", "human_requests_necessary",
                 "human_requests_unnecessary", "time_to_90_s", "real_time_factor",
                 "explored_curve")
COLUMNS = ("config", "experiment", "robots", "control_mode", "worlds", "trials", "finished",
           "mean_trial_time_s", "mean_time_to_90_s", "mean_explored_fraction",
           "mean_victims_found", "mean_victims_identified_fraction", "false_tags", "collisions",
           "incapacitations", "stuck_at_end", "human_requests_necessary",
           "human_requests_unnecessary")


def trial_folder(out: Path, config: str, world: str, seed: int) -> Path:
    """Where the mission of ``config`` in ``world`` with ``seed`` writes its files."""
    return Path(out) / config / f"{Path(world).stem}_s{seed}"


def run_trial(config: str, world: str, seed: int, policy, max_sim_time: float,
              out: Path | None) -> dict:
    """One mission of configuration ``config`` (a :data:`CONFIGS` name) as a trial row."""
    c = BY_NAME[config]
    folder = None if out is None else trial_folder(out, config, world, seed)
    scenario = mission_scenario(load_scenario(scenario_name=c.scenario), world=world, seed=seed,
                                max_sim_time=max_sim_time)
    result = run_mission(MissionOptions(scenario=scenario, policy=policy, out=folder,
                                        progress=False))
    series = (read_timeseries(result.paths["timeseries"]) if "timeseries" in result.paths
              else None)
    return trial_row(c, world, seed, result.metrics, series)


def load_trial(config: str, world: str, seed: int, out: Path) -> dict | None:
    """The trial row of a mission already written under ``out`` (None if it has no
    ``metrics.json``): ``--summarize-only`` rebuilds the tables of a cut-short run."""
    path = trial_folder(out, config, world, seed) / "metrics.json"
    if not path.is_file():
        return None
    series_path = path.with_name("timeseries.csv")
    try:
        return trial_row(BY_NAME[config], world, seed, json.loads(path.read_text()),
                         read_timeseries(series_path) if series_path.is_file() else None)
    except (KeyError, ValueError) as e:
        raise ValueError(f"{path}: not a mission metrics file of scripts/experiments.py "
                         f"({type(e).__name__}: {e})") from e


def explored_curve(series: dict | None) -> list:
    """``[[t, fraction], ...]`` at each increase of the explored fraction of a mission's
    ``timeseries.csv`` (``read_timeseries``), starting with the first sample."""
    if series is None:
        return []
    curve = []
    for t, f in zip(series["time_s"], series["explored_fraction"]):
        if not curve or f > curve[-1][1] + 1e-12:
            curve.append([round(float(t), 2), round(float(f), 6)])
    return curve


def time_to(curve: list, fraction: float) -> float | None:
    """The first time of ``curve`` (:func:`explored_curve`) at which ``fraction`` is explored."""
    for t, f in curve:
        if f >= fraction - 1e-6:
            return t
    return None


def trial_row(c: Config, world: str, seed: int, m: dict, series: dict | None = None) -> dict:
    """A trial row of :data:`TRIAL_COLUMNS` from a mission's metrics (``MissionResult.metrics``;
    ``time_to_coverage_s`` is present when the mission wrote its files) and its time series."""
    reach = (m.get("time_to_coverage_s") or {}).get(f"{COVERAGE_MARK:g}")
    return {"config": c.name, "world": m.get("world", Path(world).stem), "seed": seed,
            "robots": c.robots, "mode": c.mode, "finished": bool(m["finished"]),
            "trial_time_s": round(float(m["sim_time_s"]), 1),
            "explored_fraction": round(float(m["explored_fraction"]), 4),
            "victims_found": int(m["victims_found"]), "victims_total": int(m["victims_total"]),
            "false_tags": int(m["false_tags"]), "collisions": int(m["collisions"]),
            "incapacitations": int(m["incapacitations"]),
            # (Metrics of format 2 counted a stuck run open at the end as an incapacitation.)
            "stuck_at_end": int(m.get("stuck_at_end", 0)),
            "human_requests_necessary": int(m["human_requests_necessary"]),
            "human_requests_unnecessary": int(m["human_requests_unnecessary"]),
            "time_to_90_s": None if reach is None else round(float(reach), 1),
            "real_time_factor": round(float(m["real_time_factor"]), 2),
            "explored_curve": explored_curve(series)}


def _mean(xs):
    xs = [x for x in xs if x is not None]
    return round(sum(xs) / len(xs), 4) if xs else None


def summarize(trials: list[dict]) -> list[dict]:
    """Per configuration (in :data:`CONFIGS` order, those present in ``trials``) the section 6.1
    metrics: means over trials for times, explored fraction and victims; totals for counts.
    ``mean_time_to_90_s`` is None unless every trial reached 90 % explored."""
    rows = []
    for c in CONFIGS:
        ts = [t for t in trials if t["config"] == c.name]
        if not ts:
            continue
        with_victims = [t for t in ts if t["victims_total"] > 0]
        reach = [t["time_to_90_s"] for t in ts]
        rows.append({
            "config": c.name, "experiment": c.experiment, "robots": c.robots,
            "control_mode": c.mode, "worlds": " ".join(sorted({t["world"] for t in ts})),
            "trials": len(ts), "finished": sum(t["finished"] for t in ts),
            "mean_trial_time_s": round(_mean([t["trial_time_s"] for t in ts]), 1),
            "mean_time_to_90_s": (None if any(r is None for r in reach)
                                  else round(_mean(reach), 1)),
            "mean_explored_fraction": _mean([t["explored_fraction"] for t in ts]),
            "mean_victims_found": _mean([t["victims_found"] for t in ts]),
            "mean_victims_identified_fraction": _mean(
                [t["victims_found"] / t["victims_total"] for t in with_victims]),
            **{k: sum(t[k] for t in ts) for k in (
                "false_tags", "collisions", "incapacitations", "stuck_at_end",
                "human_requests_necessary", "human_requests_unnecessary")}})
    return rows


def team_pairs(trials: list[dict], team: str, one: str) -> list[dict]:
    """Per world and seed run by both ``team`` and ``one``: the single robot's final explored
    fraction, its time to reach it and the team's (None if the team never did)."""
    ones = {(t["world"], t["seed"]): t for t in trials if t["config"] == one}
    pairs = []
    for t in trials:
        o = ones.get((t["world"], t["seed"]))
        if t["config"] != team or o is None:
            continue
        # The last sample of its time series (the metrics' final poll may be a cell ahead).
        target = o["explored_curve"][-1][1] if o["explored_curve"] else o["explored_fraction"]
        pairs.append({"world": t["world"], "seed": t["seed"], "explored_fraction": target,
                      "one_s": time_to(o["explored_curve"], target),
                      "team_s": time_to(t["explored_curve"], target)})
    return pairs


def check_claims(rows: list[dict], trials: list[dict]) -> list[dict]:
    """Issue 7's claims on the like-for-like rows of the module docstring. Each claim is a dict
    with ``claim``, ``compares`` ([row, baseline row]), ``holds`` (None when a row is missing)
    and ``detail`` (the numbers); the team claims also carry their per-world ``pairs``."""
    by = {r["config"]: r for r in rows}
    claims = []
    pair_details, pairs_hold, semi_total, auto_total, missing = [], True, 0, 0, False
    for semi, auto in SEMI_CLAIMS:
        if semi not in by or auto not in by:
            missing = True
            continue
        s, a = by[semi], by[auto]
        explores = s["mean_explored_fraction"] >= a["mean_explored_fraction"]
        fewer = s["incapacitations"] < a["incapacitations"]
        no_more = s["incapacitations"] <= a["incapacitations"]
        pairs_hold &= explores and no_more
        semi_total += s["incapacitations"]
        auto_total += a["incapacitations"]
        pair_details.append(
            f"{semi} vs {auto}: explored {100 * s['mean_explored_fraction']:.1f} % vs "
            f"{100 * a['mean_explored_fraction']:.1f} % ({'>=' if explores else '<'}), "
            f"incapacitations {s['incapacitations']} vs {a['incapacitations']} "
            f"({'fewer' if fewer else 'equal' if no_more else 'more'}; stuck at the end, not "
            f"judged: {s['stuck_at_end']} vs {a['stuck_at_end']})")
    claim = {"claim": "semi-autonomous explores at least as much as autonomous, with fewer "
                      "incapacitations", "compares": [" + ".join(p[0] for p in SEMI_CLAIMS),
                                                      " + ".join(p[1] for p in SEMI_CLAIMS)],
             "holds": None, "detail": "not run"}
    if not missing:
        claim["holds"] = bool(pairs_hold and semi_total < auto_total)
        claim["detail"] = "; ".join(pair_details) + (
            f"; in all {semi_total} vs {auto_total} "
            f"({'fewer' if semi_total < auto_total else 'not fewer'})")
    claims.append(claim)
    for team, one in TEAM_CLAIMS:
        claim = {"claim": "a team finishes sooner than one robot (time to the single robot's "
                          "coverage)", "compares": [team, one], "holds": None,
                 "detail": "not run", "pairs": []}
        pairs = team_pairs(trials, team, one)
        if team in by and one in by and pairs:
            t, o = by[team], by[one]
            reached = all(q["team_s"] is not None and q["one_s"] is not None for q in pairs)
            team_mean = _mean([q["team_s"] for q in pairs]) if reached else None
            one_mean = _mean([q["one_s"] for q in pairs])
            claim["holds"] = bool(reached and team_mean < one_mean)
            claim["pairs"] = pairs
            claim["detail"] = (
                "time to the single robot's final coverage ("
                + ", ".join(f"{q['world']} {100 * q['explored_fraction']:.1f} %: "
                            f"{_fmt(q['team_s'])} s vs {_fmt(q['one_s'])} s" for q in pairs)
                + f"): mean {_fmt(team_mean)} s vs {_fmt(one_mean)} s"
                + ("" if reached else " (the team never reached it in some world)")
                + f"; mean trial time {t['mean_trial_time_s']} s vs {o['mean_trial_time_s']} s;"
                f" explored {100 * t['mean_explored_fraction']:.1f} % vs "
                f"{100 * o['mean_explored_fraction']:.1f} %")
        claims.append(claim)
    return claims


def _fmt(x, pct=False):
    if x is None:
        return "-"
    return f"{100 * x:.1f}" if pct else f"{x:g}"


def markdown(rows: list[dict], claims: list[dict]) -> str:
    lines = ["| config | experiment | robots | control mode | worlds | trials (mission over) | "
             "mean trial time (s) | mean time to 90 % (s) | mean explored % | mean victims "
             "(% identified) | false tags | collisions | incapacitations (stuck at the end) | "
             "human requests (necessary / unnecessary) |", "|" + "---|" * 14]
    for r in rows:
        lines.append(
            f"| {r['config']} | {r['experiment']} | {r['robots']} | {r['control_mode']} | "
            f"{r['worlds']} | {r['trials']} ({r['finished']}) | {r['mean_trial_time_s']} | "
            f"{_fmt(r['mean_time_to_90_s'])} | {_fmt(r['mean_explored_fraction'], True)} | "
            f"{_fmt(r['mean_victims_found'])} "
            f"({_fmt(r['mean_victims_identified_fraction'], True)}) | {r['false_tags']} | "
            f"{r['collisions']} | {r['incapacitations']} ({r['stuck_at_end']}) | "
            f"{r['human_requests_necessary']} / "
            f"{r['human_requests_unnecessary']} |")
    lines += ["", "| claim | compares | holds | numbers |", "|---|---|---|---|"]
    for c in claims:
        holds = {True: "yes", False: "no", None: "not run"}[c["holds"]]
        lines.append(f"| {c['claim']} | {c['compares'][0]} vs {c['compares'][1]} | {holds} | "
                     f"{c['detail']} |")
    return "\n".join(lines) + "\n"


def report_markdown(doc: dict) -> str:
    """The ``--report`` body: how many missions, the seeds and worlds, then
    :func:`markdown`'s table and claims (nothing of wall time)."""
    st = doc["settings"]
    worlds = "; ".join(f"{kind} {' '.join(map(str, ws))}" for kind, ws in st["worlds"].items())
    return (f"{st['missions_done']} of {st['missions']} missions, seeds "
            f"{' '.join(map(str, st['seeds']))}, "
            f"at most {st['max_sim_time_s']:g} simulated s each, policy {st['policy']} "
            f"learning online; worlds: {worlds}.\n\n" + markdown(doc["table"], doc["claims"]))


def write_results(trials: list[dict], out: Path, *, settings: dict) -> dict:
    """Writes ``experiments.csv``, ``.md`` and ``.json`` into ``out`` (atomically); returns the
    JSON document."""
    rows = summarize(trials)
    claims = check_claims(rows, trials)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    text = io.StringIO()
    w = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_text(out / "experiments.csv", text.getvalue())
    write_text(out / "experiments.md", markdown(rows, claims))
    doc = {"format_version": FORMAT_VERSION, "settings": settings,
           "configs": [dataclasses.asdict(c) for c in CONFIGS], "table": rows,
           "claims": claims, "trials": trials}
    write_text(out / "experiments.json", json.dumps(doc, indent=2) + "\n")
    return doc


@user_errors
def main(argv=None) -> int:
    p = make_parser(__doc__, parents=[common(seeds=list(range(8)), out=REQUIRED, quiet=True,
                                             jobs=2, batch=True)])
    p.add_argument("--max-sim-time", type=positive_float, default=1800.0, metavar="T",
                   help="time limit per mission (simulated seconds)")
    p.add_argument("--policy", type=Path, default=DEFAULT_POLICY,
                   help="policy file of scripts/train_maxq.py")
    p.add_argument("--worlds-structured", nargs="+", type=world_name, default=list(STRUCTURED),
                   metavar="WORLD", help="the structured worlds (names or world-spec files)")
    p.add_argument("--worlds-unstructured", nargs="+", type=world_name,
                   default=list(UNSTRUCTURED), metavar="WORLD",
                   help="the unstructured worlds (names or world-spec files)")
    p.add_argument("--configs", nargs="+", default=[c.name for c in CONFIGS],
                   choices=[c.name for c in CONFIGS], help="the configurations to run")
    p.add_argument("--summarize-only", action="store_true",
                   help="run nothing: rebuild the tables from the missions already in --out")
    p.add_argument("--report", type=Path,
                   help="also write the table and claims as stamped Markdown "
                        "(docs/results/NAME.md)")
    args = p.parse_args(argv)
    check_outputs(args)
    if not args.summarize_only:
        check_policy(args.policy, "maxq", "--policy")
    worlds = {"structured": args.worlds_structured, "unstructured": args.worlds_unstructured}
    # Unstructured first, one robot before the team: a run cut short has whole claim pairs
    # (semi vs autonomous, then team vs one robot) rather than unmatched rows.
    chosen = sorted((BY_NAME[n] for n in args.configs),
                    key=lambda c: (c.kind != "unstructured", c.robots))
    for kind, names in worlds.items() if not args.summarize_only else ():
        check_worlds(names, robots=max([c.robots for c in chosen if c.kind == kind] or [1]),
                     flag=f"--worlds-{kind}")
    jobs = [(c.name, w, s, args.policy, args.max_sim_time, args.out)
            for c in chosen for w in worlds[c.kind] for s in args.seeds]
    settings = {"seeds": args.seeds, "max_sim_time_s": args.max_sim_time,
                "policy": str(args.policy), "worlds": worlds, "learn_online": True,
                "command": "python scripts/experiments.py " + " ".join(
                    sys.argv[1:] if argv is None else argv),
                "missions": len(jobs)}
    if args.summarize_only:
        trials = [t for t in (load_trial(*j[:3], args.out) for j in jobs) if t is not None]
        if not trials:
            p.error(f"--summarize-only: no mission metrics.json under {args.out}")
    else:
        done = {}

        def partial(i, row):  # the tables so far, so a run cut short keeps what it measured
            done[i] = row
            write_results([done[k] for k in sorted(done)], args.out,
                          settings={**settings, "missions_done": len(done)})

        policy = shipped(args.policy)  # the policy travels with each mission, as bytes
        run_jobs(run_trial, [j[:3] + (policy,) + j[4:] for j in jobs], jobs=args.jobs,
                 desc="experiments", progress=not args.quiet, on_result=partial,
                 batch=batch_options(args, args.out), out_arg=5,
                 keys=[f"{j[0]}/{Path(j[1]).stem}/s{j[2]}" for j in jobs])
        trials = [done[k] for k in sorted(done)]
    doc = write_results(trials, args.out, settings={**settings, "missions_done": len(trials)})
    if args.report:
        write_report(args.report, title="Section 6.1: the four experiments as 3D missions",
                     body=report_markdown(doc), script=__file__, argv=argv)
    print((args.out / "experiments.md").read_text())
    for c in doc["claims"]:
        verdict = {True: "HOLDS", False: "DOES NOT HOLD", None: "NOT RUN"}[c["holds"]]
        print(f"{verdict}: {c['claim']} ({c['compares'][0]} vs {c['compares'][1]}): "
              f"{c['detail']}")
    print(json.dumps({"wrote": [str(args.out / n) for n in
                                ("experiments.csv", "experiments.md", "experiments.json")]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
