"""Mission benchmark: real-time factor of the World 4 single-robot mission (issue 6's target: at
least 10 on a 2-core machine).

The whole mission diagram runs as ``scripts/run_mission.py --world world4`` does: the P3AT plant,
the INS, the move controller, four range scanners and the scan assembler, the terrain
categorizer, the victim sensor, the FrontierMap, the mission monitor and the MAXQ executive
with the shipped policy, learning online, until the mission is over. The real-time factor is
simulated seconds per wall second; the CPU figure (simulated seconds per process CPU second)
is also reported because the machine may be shared. Nothing is written but the numbers.

Beside it, in the same run, the ceiling the physics sets: the same plant (World 4, one P3AT,
the scenario's plant settings) with nothing else in the diagram, its wheel servos holding the
robot still, for ``PLANT_ONLY_SIM_TIME`` s. No mission can run faster than that on the machine.
Earlier measurements, the profile of the mission and what was tried for speed:
``docs/results/recorded/benchmark_mission.md``.
"""

import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.mission_runner import DEFAULT_POLICY, MissionOptions, mission_scenario, run_mission
from diagrams.rescue import AddRescuePlant
from diagrams.scenario import Scenario

WORLD = "world4"
MAX_SIM_TIME = 1500.0
PLANT_ONLY_SIM_TIME = 30.0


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


def run(out_dir) -> dict:
    wall0, cpu0 = time.perf_counter(), time.process_time()
    scenario = mission_scenario(world=WORLD, robots=1, seed=0, max_sim_time=MAX_SIM_TIME)
    result = run_mission(MissionOptions(scenario=scenario, policy=DEFAULT_POLICY, out=None,
                                        progress=False))
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    m = result.metrics
    sim = float(m["sim_time_s"])
    plant_rtf, time_step = plant_only_real_time_factor()
    return {
        "mission_world": WORLD,
        "mission_robots": 1,
        "mission_finished": bool(result.finished),
        "mission_explored_fraction": round(float(m["explored_fraction"]), 3),
        "mission_sim_time_s": round(sim, 2),
        "mission_wall_time_s": round(wall, 2),
        "mission_real_time_factor": round(sim / wall, 2),
        "mission_cpu_real_time_factor": round(sim / cpu, 2),
        "mission_plant_only_real_time_factor": round(plant_rtf, 2),
        "mission_plant_time_step_s": time_step,
        "target_real_time_factor": 10.0,
    }
