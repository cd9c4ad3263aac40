"""Mission benchmark: real-time factors of World 4 missions (issue 22's targets: at least 25 with
one robot and 10 with three, on a 2-core machine).

The whole mission diagram runs as ``scripts/run_mission.py --world world4`` does: the P3AT plant,
the INS, the move controller, four range scanners and the scan assembler, the terrain
categorizer, the victim sensor, the FrontierMap, the mission monitor and the MAXQ executive
with the shipped policy, learning online. :func:`one_robot` runs the single-robot mission until
it is over; :func:`three_robots` the three-robot team for ``TEAM_SIM_TIME`` simulated seconds.
The real-time factor is simulated seconds per wall second; the CPU figure (simulated seconds
per process CPU second) is also reported because the machine may be shared. Nothing is written
but the numbers.

Beside it, in the same run, the ceiling the physics sets: the same plant (World 4, one P3AT,
the scenario's plant settings) with nothing else in the diagram, its wheel servos holding the
robot still, for ``PLANT_ONLY_SIM_TIME`` s. No mission can run faster than that on the machine.
Earlier measurements: ``docs/results/recorded/benchmark_mission.md``; the profile per system:
``scripts/benchmark.py --profile``.
"""

import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from ._compat import mission_options
from diagrams.mission_runner import run_mission
from diagrams.rescue import AddRescuePlant
from diagrams.scenario import Scenario

WORLD = "world4"
MAX_SIM_TIME = 1500.0
PLANT_ONLY_SIM_TIME = 30.0
TEAM_SIM_TIME = 120.0


def plant_only_real_time_factor(scenario: Scenario | None = None,
                                sim_time: float = PLANT_ONLY_SIM_TIME) -> tuple[float, float]:
    """(real-time factor, plant time step in s) of the plant of ``scenario`` (default: World 4,
    one robot) alone: its P3ATs' wheel servos hold them still (desired wheel angles and speeds
    0); no sensors, controllers or learning."""
    scenario = scenario or Scenario(world=WORLD)
    builder = DiagramBuilder()
    rescue_plant = AddRescuePlant(builder, scenario)
    plant = rescue_plant.plant
    for instance in rescue_plant.instances.values():
        port = plant.get_desired_state_input_port(instance)
        hold = builder.AddSystem(ConstantVectorSource(np.zeros(port.size())))
        builder.Connect(hold.get_output_port(), port)
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(sim_time)
    return sim_time / (time.perf_counter() - start), scenario.plant_config.time_step


def _mission(robots: int, max_sim_time: float, prefix: str) -> dict:
    """Runs the World 4 mission of ``robots`` robots (seed 0) and returns its figures."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    result = run_mission(mission_options(world=WORLD, robots=robots, seed=0,
                                         max_sim_time=max_sim_time))
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    m = result.metrics
    sim = float(m["sim_time_s"])
    return {
        f"{prefix}_finished": bool(result.finished),
        f"{prefix}_explored_fraction": round(float(m["explored_fraction"]), 3),
        f"{prefix}_sim_time_s": round(sim, 2),
        f"{prefix}_wall_time_s": round(wall, 2),
        f"{prefix}_real_time_factor": round(sim / wall, 2),
        f"{prefix}_cpu_real_time_factor": round(sim / cpu, 2),
    }


def one_robot(out_dir=None) -> dict:
    """The World 4 single-robot mission, to its end (at most ``MAX_SIM_TIME`` s)."""
    return {"mission_world": WORLD, "mission_robots": 1,
            **_mission(1, MAX_SIM_TIME, "mission"), "target_real_time_factor": 25.0}


def three_robots(out_dir=None) -> dict:
    """The first ``TEAM_SIM_TIME`` simulated seconds of the World 4 three-robot mission."""
    return {**_mission(3, TEAM_SIM_TIME, "team3"), "team3_target_real_time_factor": 10.0}


def plant_only(out_dir=None) -> dict:
    """The ceiling: :func:`plant_only_real_time_factor` of World 4 with one robot."""
    plant_rtf, time_step = plant_only_real_time_factor()
    return {"mission_plant_only_real_time_factor": round(plant_rtf, 2),
            "mission_plant_time_step_s": time_step}


def run(out_dir) -> dict:
    return {**one_robot(), **three_robots(), **plant_only()}
