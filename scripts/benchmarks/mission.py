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
Measured (2026-12-21, ``python scripts/benchmark.py --out DIR --only mission``), the plant step
10 ms since that day: the mission 6.31 (564 simulated s, 100 % explored), the plant alone 26.1
(pure-Python reference 0.216 s). In the same minutes, on the other core, the code before the
change (5 ms step): the mission 4.86 (572 s), the plant alone 12.5 (reference 0.307 s), so the
10 ms step makes the mission 1.3x faster and the plant 2.1x. The sensors, controllers, map and
learning take three quarters of the mission's wall time. A py-spy profile of the whole mission
(``py-spy record --native``): the plant's step 38 % (its SAP solve 33 %, the WheelDrive output it
reads 4 %), the range scanners' renders 15 % (a 1 x 100 strip renders in 1.35 ms in World 4, of
which 0.8 ms is VTK's cost per render and per object and the rest the triangles in its frustum),
the victim sensor 5 %, the mission monitor 5 %, the move controller, INS and wheel drive 4 % each,
the Simulator re-collecting witness functions after each unrestricted update (every plant step)
4 %, the terrain categorizer 3 %. The target of 10 was not reached that day: even with every
Python system free the mission would have run at about 16. Tried and dropped: two scanners
sharing one 2 x 100 camera (its 127 deg frustum renders in 2.7 ms, as much as two strips), and a
20 ms step (climbs 2.79 s against the cell level's 2.4 s, rotations and blocked moves spread
out).

The machine, not the code, decides whether the target is met. Later the same night (reference
0.22-0.41 s) this code ran the mission at 4.42 alone, and at 5.03 and 5.05 (two runs in a row)
while, on the other core, the code of 2026-12-14 (ac9932e, 5 ms step, its own benchmark) ran it
at 3.55; that code had measured 10.27 alone on 2026-12-14's machine. So this code is 1.4x
faster than code that met the target, and the machine runs it about 2.5-3x slower than then.

On 2026-12-22 (same code, 319cfff, alone on the machine, three runs in a row) the mission ran at
11.43, 10.39 and 11.09 (564 simulated s, 100 % explored; references 0.116, 0.215 and 0.116 s),
the plant alone at 41.9, 38.0 and 36.2: the target is met on that day's machine, by 4-14 %.
With the re-centring (f35bb3f, later that day, three runs in a row): 11.47, 11.19 and 12.21
(614 simulated s, 100 % explored; references 0.209, 0.111 and 0.112 s).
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
