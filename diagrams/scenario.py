"""The typed Scenario of a simulation: world, robots, seed, simulator and plant settings, noise.

Loaded in layers with :func:`load_scenario` (``pydrake.common.yaml.yaml_load_typed``): a file, a
named section of it (``diagrams/scenarios.yaml`` holds ``Defaults`` and ``OneOfEverything``),
then an override string such as ``"{random_seed: 3}"``.
"""


import dataclasses
import os
from pathlib import Path
from typing import List, Optional

from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from systems.ins import InsConfig
from systems.move_controller import MoveControllerConfig
from systems.wheel_sensors import WheelSensorsConfig

SCENARIOS_FILE = Path(__file__).resolve().parent / "scenarios.yaml"

# Start headings of a robot (Drake yaw = index * pi/2), as in worlds.spec.
HEADINGS = ("east", "north", "west", "south")


@dataclasses.dataclass
class RobotConfig:
    """One robot of the team."""

    # The robot's number: it starts on the world spec's cell holding this digit (1..9) and is
    # named ``robot<number>`` (model instance and port prefix).
    number: int = 1
    # Start heading: east (yaw 0), north (pi/2), west (pi) or south (-pi/2).
    heading: str = "east"

    @property
    def name(self) -> str:
        return f"robot{self.number}"


def _default_plant_config() -> MultibodyPlantConfig:
    # 10 ms step with the convex "lagged" approximation (needed by the PD wheel servos) and point
    # contact; why 10 ms and not 5 or 20: docs/decisions/plant-step-10ms.md.
    return MultibodyPlantConfig(time_step=0.01, discrete_contact_approximation="lagged",
                                contact_model="point", penetration_allowance=0.001)


def _default_simulator_config() -> SimulatorConfig:
    return SimulatorConfig(target_realtime_rate=0.0, publish_every_time_step=False)


@dataclasses.dataclass
class Scenario:
    """Everything that defines one simulation run."""

    # A named world (world1..world4) or the path of a world-spec YAML file.
    world: str = "world1"
    # Seed of the world's object layout (rubble boxes, furniture yaw); 0 = checked-in SDF.
    world_seed: int = 0
    # The robots; each starts on its number's start cell of the world spec.
    robots: List[RobotConfig] = dataclasses.field(default_factory=lambda: [RobotConfig()])
    # Seed of all sensor noise (INS, encoders); same seed => bit-identical runs.
    random_seed: int = 0
    # The maximum simulation time (in seconds).
    simulation_duration: float = 10.0
    # Drake's simulator settings (integration only matters for continuous parts; none here).
    simulator_config: SimulatorConfig = dataclasses.field(
        default_factory=_default_simulator_config)
    # The MultibodyPlant settings (time_step in seconds, contact approximation).
    plant_config: MultibodyPlantConfig = dataclasses.field(
        default_factory=_default_plant_config)
    # INS noise model.
    ins: InsConfig = dataclasses.field(default_factory=InsConfig)
    # Encoders and battery.
    wheel_sensors: WheelSensorsConfig = dataclasses.field(default_factory=WheelSensorsConfig)
    # Motion primitives: speed profile, gains, tolerances.
    move: MoveControllerConfig = dataclasses.field(default_factory=MoveControllerConfig)
    # Start a Meshcat visualizer (when the builder is given no Meshcat, one is created).
    meshcat: bool = False
    # How often the Meshcat visualizer sends the bodies' poses (in s). Each robot is about ten
    # bodies, and every pose is a websocket message the page handles on its one thread: at
    # Drake's default 1/64 s a two-robot teleop page on a 2-core machine fell seconds behind.
    meshcat_publish_period: float = 1 / 32
    # Wheel speed limit of the motors (in rad/s).
    max_wheel_speed: float = 6.4
    # Add every robot's senses (four range scanners + ScanAssembler, TerrainCategorizer, victim
    # sensor; systems.scan_assembler.AddRobotSenses) with one headless renderer per robot.
    senses: bool = False

    def validate(self) -> None:
        """Checks fields that do not need the world; raises ValueError naming the field."""
        if not self.robots:
            raise ValueError("Scenario.robots is empty; expected at least one robot, e.g. "
                             "robots: [{number: 1}]")
        numbers = [r.number for r in self.robots]
        if len(set(numbers)) != len(numbers):
            raise ValueError(f"Scenario.robots has a repeated robot number: {numbers}")
        for r in self.robots:
            if not 1 <= r.number <= 9:
                raise ValueError(f"Scenario.robots: robot number {r.number} is out of range; "
                                 "expected 1..9 (a start digit of the world spec)")
            if r.heading not in HEADINGS:
                raise ValueError(f"Scenario.robots: robot {r.number} has heading "
                                 f"{r.heading!r}; expected one of {', '.join(HEADINGS)}")
        if not self.simulation_duration > 0:
            raise ValueError("Scenario.simulation_duration must be > 0 (in seconds), got "
                             f"{self.simulation_duration!r}")
        if not self.meshcat_publish_period > 0:
            raise ValueError("Scenario.meshcat_publish_period must be > 0 (in seconds), got "
                             f"{self.meshcat_publish_period!r}")
        if not self.plant_config.time_step > 0:
            raise ValueError("Scenario.plant_config.time_step must be > 0: the P3AT's PD wheel "
                             "servos need a discrete plant")
        if self.plant_config.discrete_contact_approximation not in ("lagged", "sap"):
            raise ValueError("Scenario.plant_config.discrete_contact_approximation must be "
                             "'lagged' or 'sap' (the PD wheel servos need a convex "
                             f"approximation), got "
                             f"{self.plant_config.discrete_contact_approximation!r}")
        self.ins.validate()
        self.wheel_sensors.validate()
        self.move.validate()


def load_scenario(*, filename: Optional[str | os.PathLike] = None,
                  scenario_name: Optional[str] = None,
                  scenario_text: str = "{}") -> Scenario:
    """Loads a Scenario in layers: defaults, then ``scenario_name`` of ``filename`` (default
    ``diagrams/scenarios.yaml`` when a name is given), then the YAML ``scenario_text``."""
    result = Scenario()
    if scenario_name is not None or filename is not None:
        path = Path(filename) if filename is not None else SCENARIOS_FILE
        if not path.exists():
            raise ValueError(f"scenario file {str(path)!r} does not exist")
        if scenario_name is not None:
            import yaml

            names = list((yaml.safe_load(path.read_text()) or {}).keys())
            if scenario_name not in names:
                raise ValueError(f"unknown scenario {scenario_name!r} in {path}; expected one of "
                                 f"{', '.join(names)}")
        result = yaml_load_typed(filename=str(path), child_name=scenario_name, defaults=result)
    result = yaml_load_typed(data=scenario_text, defaults=result)
    result.validate()
    return result
