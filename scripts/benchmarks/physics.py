"""Physics benchmark: real-time factor of one P3AT driving a World 3 route under INS feedback.

The route (from robot 1's start, facing east) crosses the south-middle office, leaves through its
north door, drives west over the small rubble at (4, 1), south, then east along row 7 over the
rubble at (7, 1) into the south-east office and back into the start office, with two SCANs: 35
primitives, about two simulated minutes. The real-time factor is simulated seconds per wall
second; the CPU figure (simulated seconds per process CPU second) is also reported because the
machine is shared.
"""

import math
import pathlib
import time

from diagrams.driver import PrimitiveDriver
from diagrams.rescue import MakeRescueDiagram, MakeSimulator
from systems.primitives import ROTATION_YAW, Primitive, Status

from ._compat import scenario_of

F, S = Primitive.FORWARD, Primitive.SCAN
L, R = Primitive.ROTATE_LEFT, Primitive.ROTATE_RIGHT
E, W = Primitive.ROTATE_FRONT, Primitive.ROTATE_BACK
WORLD3_ROUTE = (
    [L, F, E, F, L, F, F, F, S, W, F, F, F, F, R, F, F, F, S, E]
    + [F] * 7 + [W, F, F, F, R, F, E, F]
)


def expected_cells(spec, start: tuple[int, int], yaw: float, plan) -> list[tuple[int, int]]:
    """The cell the robot should be in after each primitive (grid logic, no physics)."""
    row, col = start
    cells = []
    for p in plan:
        if p in ROTATION_YAW:
            yaw = ROTATION_YAW[p]
        elif p in (Primitive.FORWARD, Primitive.BACKWARD):
            s = 1 if p == Primitive.FORWARD else -1
            col += s * round(math.cos(yaw))
            row -= s * round(math.sin(yaw))
        cells.append((row, col))
    return cells


def run(out_dir: pathlib.Path, *, scenario_text: str = "{}") -> dict:
    scenario = scenario_of("{world: world3}", scenario_text)
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    driver = PrimitiveDriver(simulator, rescue, "robot1")
    spec = rescue.spec
    expected = expected_cells(spec, spec.starts[1], 0.0, WORLD3_ROUTE)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    wrong, not_done = 0, 0
    for primitive, cell in zip(WORLD3_ROUTE, expected):
        result = driver.run(primitive, timeout=60.0)
        not_done += result.status != Status.DONE
        truth = result.ground_truth_pose
        wrong += spec.cell_at(truth[0], truth[1]) != cell
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    sim_time = simulator.get_context().get_time()
    return {
        "physics_world": "world3",
        "physics_primitives": len(WORLD3_ROUTE),
        "physics_primitives_not_done": int(not_done),
        "physics_primitives_off_cell": int(wrong),
        "physics_plant_time_step_s": scenario.plant_config.time_step,
        "physics_sim_time_s": round(sim_time, 3),
        "physics_wall_time_s": round(wall, 3),
        "physics_real_time_factor": round(sim_time / wall, 2),
        "physics_cpu_real_time_factor": round(sim_time / cpu, 2),
    }

