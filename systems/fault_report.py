"""What each injected fault cost: the ``faults`` list of a mission's ``metrics.json``.

:func:`fault_records` reads the :class:`~systems.fault_schedule.FaultSchedule`'s start times
and the :class:`~systems.mission_monitor.MissionMonitor`'s metrics and time series (ground
truth) after a mission and gives, per fault of the scenario, in its order:

* ``robot``, ``kind``, ``fault`` (the text form, :meth:`FaultConfig.describe`), ``trigger``;
* ``start_s`` (None: its trigger never came, and nothing else is filled in), ``end_s`` (None
  while it lasted to the end: ``active_at_end``);
* ``incapacitated``: the monitor's reason (``flipped``, ``fell``, ``stuck``) for the robot's
  first incapacitation logged at or after the start, or None; ``incapacitated_at_s``;
  ``stuck_at_end``: an unjudged stuck run of the robot, begun after the start, was open at the end;
* ``downtime_s``: from the start until the robot's ground-truth position first lay a cell's
  width or more from where it was at the start (the rest of the mission if it never did: a
  robot that cannot move on is down; a blind one that drives on is not);
* ``explored_at_start``: the team's explored fraction at the last sample before the start.

Pure: reads its arguments, writes nothing.
"""

from __future__ import annotations

import math

import numpy as np


def _downtime(series: dict, robot: str, start: float, end: float, cell_size: float) -> float:
    t = series["time_s"]
    x, y = series[f"{robot}.truth_x"], series[f"{robot}.truth_y"]
    before = np.flatnonzero(t <= start + 1e-9)
    i0 = int(before[-1]) if before.size else 0
    moved = np.flatnonzero((t > start) & (np.hypot(x - x[i0], y - y[i0]) >= cell_size))
    return float(t[moved[0]] - start) if moved.size else float(max(end - start, 0.0))


def fault_records(faults, starts, metrics: dict, series: dict, *, cell_size: float,
                  end_time: float) -> list[dict]:
    """The cost of each fault (see the module docstring). ``faults``: (robot name,
    :class:`~systems.fault_config.FaultConfig`) pairs; ``starts``: their start times or None
    (:meth:`FaultSchedule.starts`); ``metrics``: :meth:`MissionMonitor.metrics`; ``series``:
    :meth:`MissionMonitor.series`; ``end_time``: the mission's last simulated time (s)."""
    out = []
    for (robot, fault), start in zip(faults, starts):
        record = {"robot": robot, "kind": fault.kind, "fault": fault.describe(),
                  "trigger": fault.trigger, "start_s": start}
        out.append(record)
        if start is None:
            continue
        end = math.inf if fault.duration is None else start + fault.duration
        incap = [(t, why) for t, r, why in metrics["incapacitation_log"]
                 if r == robot and t >= start - 1e-9]
        explored = series["explored_fraction"][series["time_s"] <= start + 1e-9]
        record.update({
            "end_s": float(end) if end <= end_time else None,
            "active_at_end": bool(end > end_time),
            "incapacitated": incap[0][1] if incap else None,
            "incapacitated_at_s": float(incap[0][0]) if incap else None,
            "stuck_at_end": any(r == robot and t >= start - 1e-9
                                for t, r in metrics["stuck_at_end_log"]),
            "downtime_s": _downtime(series, robot, start, end_time, cell_size),
            "explored_at_start": float(explored[-1]) if explored.size else 0.0,
        })
    return out


__all__ = ["fault_records"]
