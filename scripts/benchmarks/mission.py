"""Mission benchmark: real-time factor of the World 4 single-robot mission (issue 6's target: at
least 10 on a 2-core machine).

The whole mission diagram runs as ``scripts/run_mission.py --world world4`` does: the P3AT plant,
the INS, the move controller, four range scanners and the scan assembler, the terrain
categorizer, the victim sensor, the FrontierMap, the mission monitor and the MAXQ executive
with the shipped policy, learning online, until the mission is over. The real-time factor is
simulated seconds per wall second; the CPU figure (simulated seconds per process CPU second)
is also reported because the machine may be shared. Nothing is written but the numbers.
"""

import time

from diagrams.mission_runner import DEFAULT_POLICY, MissionOptions, run_mission

WORLD = "world4"
MAX_SIM_TIME = 1500.0


def run(out_dir) -> dict:
    wall0, cpu0 = time.perf_counter(), time.process_time()
    result = run_mission(MissionOptions(world=WORLD, robots=1, policy=DEFAULT_POLICY, seed=0,
                                        max_sim_time=MAX_SIM_TIME, out=None, progress=False))
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    m = result.metrics
    sim = float(m["sim_time_s"])
    return {
        "mission_world": WORLD,
        "mission_robots": 1,
        "mission_finished": bool(result.finished),
        "mission_explored_fraction": round(float(m["explored_fraction"]), 3),
        "mission_sim_time_s": round(sim, 2),
        "mission_wall_time_s": round(wall, 2),
        "mission_real_time_factor": round(sim / wall, 2),
        "mission_cpu_real_time_factor": round(sim / cpu, 2),
        "target_real_time_factor": 10.0,
    }
