"""Benchmark section ``usar``: MAXQ training speed on the cell-level rescue domain.

Trains the hierarchy for the issue's budget (500 trials on 100 random maps) and reports the
wall time and primitive steps per second (issue 22 asks for at most 20 s).
"""

from __future__ import annotations

from pathlib import Path

from maxq.domains.usar import experiments as E


def run(out_dir: Path) -> dict:
    result = E.train("maxq", maps=100, trials=500, seed=0, control_mode="semi-autonomous",
                     progress=False)
    return {
        "maxq_500_trials_100_maps_wall_s": round(result.wall_time_s, 2),
        "maxq_training_steps": result.steps,
        "maxq_training_steps_per_s": round(result.steps_per_s, 1),
        "target_wall_s": 20,
    }
