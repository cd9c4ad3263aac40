"""The arithmetic of ``scripts/evaluate_3d.py`` on its mission rows (pure: no files, no Drake).

Rows are :func:`diagrams.scene_eval.run_pair` rows: identity columns (``method``, ``mode``,
``robots``, ``world``, ``seed``) and per metric ``<metric>_3d`` / ``<metric>_cell`` (None where a
mission never reached it, e.g. time to 90 %). A *group* is one method, control mode and team size
(key ``method/mode/robots``).

* :func:`mean_se`: mean, standard error (sample standard deviation / sqrt(n)) and n of the
  values that are not None (the standard error is None below two values).
* :func:`summarize`: per group and per domain (``3d``, ``cell``), :func:`mean_se` of every metric.
* :func:`paired`: per control mode and team size, method A minus method B (default MAXQ minus
  frontier) mission by mission (rows matched on world and seed), per domain and metric, over the
  missions where both have the value.
* :func:`transfer`: per group and metric, 3D minus cell level mission by mission (the transfer
  gap), over the missions where both have it.
* :func:`explored_misses`: the missions of a group whose 3D explored fraction is more than
  ``points`` below the cell level's, with the kinds of the cells only the 3D run left unknown.

    summary = summarize(rows, ["explored_fraction", "time_to_90_s"])
    pairs = paired(rows, ["time_to_90_s"])            # {"autonomous/1": {"3d": {...}, ...}}
    gaps = transfer(rows, ["explored_fraction"])      # {"maxq/autonomous/1": {...}}
"""

from __future__ import annotations

import math
from collections import Counter

DOMAINS = ("3d", "cell")


def group_key(row: dict) -> str:
    """``method/mode/robots`` of a row."""
    return f"{row['method']}/{row['mode']}/{row['robots']}"


def mean_se(values) -> dict:
    """``{"mean", "standard_error", "n"}`` of the values that are not None (nor NaN); mean None
    when there are none, standard error None below two."""
    xs = [float(v) for v in values if v is not None and not (isinstance(v, float)
                                                                and math.isnan(v))]
    n = len(xs)
    if n == 0:
        return {"mean": None, "standard_error": None, "n": 0}
    mean = sum(xs) / n
    if n < 2:
        return {"mean": mean, "standard_error": None, "n": n}
    var = sum((x - mean) ** 2 for x in xs) / (n - 1)
    return {"mean": mean, "standard_error": math.sqrt(var / n), "n": n}


def groups(rows) -> dict[str, list[dict]]:
    """Group key -> its rows, in the order the keys first appear."""
    out: dict[str, list[dict]] = {}
    for r in rows:
        out.setdefault(group_key(r), []).append(r)
    return out


def summarize(rows, metrics) -> dict:
    """Group key -> {"missions": n, domain -> metric -> :func:`mean_se`}."""
    out = {}
    for key, rs in groups(rows).items():
        out[key] = {"missions": len(rs),
                    **{d: {m: mean_se(r.get(f"{m}_{d}") for r in rs) for m in metrics}
                       for d in DOMAINS}}
    return out


def _differences(rows_a, rows_b, column: str) -> list[float]:
    b_of = {(r["world"], r["seed"]): r for r in rows_b}
    out = []
    for a in rows_a:
        b = b_of.get((a["world"], a["seed"]))
        if b is not None and a.get(column) is not None and b.get(column) is not None:
            out.append(float(a[column]) - float(b[column]))
    return out


def paired(rows, metrics, a: str = "maxq", b: str = "frontier") -> dict:
    """``mode/robots`` -> domain -> metric -> :func:`mean_se` of A minus B, mission by mission,
    for every control mode and team size where both methods ran."""
    by = groups(rows)
    out = {}
    for key, rs in by.items():
        method, mode, robots = key.split("/")
        other = by.get(f"{b}/{mode}/{robots}")
        if method != a or other is None:
            continue
        out[f"{mode}/{robots}"] = {d: {m: mean_se(_differences(rs, other, f"{m}_{d}"))
                                       for m in metrics} for d in DOMAINS}
    return out


def transfer(rows, metrics) -> dict:
    """Group key -> metric -> :func:`mean_se` of 3D minus cell level, mission by mission."""
    out = {}
    for key, rs in groups(rows).items():
        out[key] = {m: mean_se(None if r.get(f"{m}_3d") is None or r.get(f"{m}_cell") is None
                               else float(r[f"{m}_3d"]) - float(r[f"{m}_cell"]) for r in rs)
                    for m in metrics}
    return out


def explored_misses(rows, points: float = 0.03) -> list[dict]:
    """Per row whose 3D explored fraction is more than ``points`` below its cell-level one:
    its identity, both fractions, the kinds (``open``, ``small_rubble``, ...) of the cells
    unknown in 3D but known at the cell level, counted, and what the 3D map misread (``"open as
    non_climbable"``: count), how many walls it saw on open edges, how many robots ended with
    frontier cells in view but none reachable (sealed in), and the bump edges on open edges."""
    out = []
    for r in rows:
        gap = r["explored_fraction_3d"] - r["explored_fraction_cell"]
        if gap >= -points:
            continue
        known_cell = {(c[0], c[1]) for c in r.get("unexplored_cell") or []}
        only_3d = [c for c in r.get("unexplored_3d") or [] if (c[0], c[1]) not in known_cell]
        errors = r.get("map_errors_3d") or {}
        out.append({"mission_id": r["mission_id"], "gap": gap,
                    "explored_3d": r["explored_fraction_3d"],
                    "explored_cell": r["explored_fraction_cell"],
                    "finished_3d": r.get("finished_3d"),
                    "unexplored_only_3d": dict(Counter(c[2] for c in only_3d).most_common()),
                    "misread_3d": dict(Counter(f"{c[2]} as {c[3]}" for c in
                                               errors.get("misread", [])).most_common()),
                    "phantom_walls_3d": len(errors.get("phantom_walls", [])),
                    "incapacitations_3d": r.get("incapacitations_3d"),
                    "collisions_3d": r.get("collisions_3d"),
                    "frontier_left_3d": sum(e["frontier_left"] for e in r.get("end_state_3d")
                                            or []),
                    "reachable_left_3d": sum(e["reachable_left"] for e in r.get("end_state_3d")
                                             or []),
                    "sealed_robots_3d": sum(1 for e in r.get("end_state_3d") or []
                                            if e["frontier_left"] and not e["reachable_left"]),
                    "bump_walls_on_open_edges_3d": max(
                        [len(e["bump_walls_on_open_edges"]) for e in r.get("end_state_3d") or []]
                        + [0])})
    return out


def outcome_rates(rows) -> dict:
    """Primitive outcome (``FORWARD:BLOCKED``, ...) -> mean count per mission over ``rows``."""
    total = Counter()
    for r in rows:
        total.update(r.get("outcomes_3d") or {})
    return {k: v / max(1, len(rows)) for k, v in sorted(total.items())}


__all__ = ["DOMAINS", "explored_misses", "group_key", "groups", "mean_se", "outcome_rates",
           "paired", "summarize", "transfer"]
