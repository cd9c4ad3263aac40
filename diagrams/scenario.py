"""The typed Scenario of a simulation: world, robots, seed, simulator and plant settings, noise,
and every setting of a mission's systems (senses, team map, monitor, executive, task, operator).

Loaded in layers with :func:`load_scenario` (Drake's ``yaml_load_typed``, through
:func:`diagrams.typed_yaml.load_typed`), as Drake's ``hardware_sim`` loads its Scenario: the
defaults, then a named section of a file (``diagrams/scenarios.yaml`` names ``Defaults``,
``OneOfEverything``, ``Mission``, the Table 7 and the section 6.1 configurations), then an
override string such as ``"{random_seed: 3, executive: {learn: false}}"``::

    scenario = load_scenario(scenario_name="Table7_3auto", scenario_text="{world: world4}")

Every layer is checked against the schema first (:mod:`diagrams.scenario_check`: unknown fields,
wrong types, a robot without its ``number``, YAML aliases), and a bad scenario is a
:class:`fileio.UserError` naming ``file:line:column`` (or ``--scenario-text:line:column``).

:func:`diagrams.rescue.MakeRescueDiagram` reads the world, robot, noise and sense fields;
:func:`diagrams.mission.MakeMissionDiagram` also the mission fields. Neither writes to it.
"""


import dataclasses
import math
import os
from pathlib import Path
from typing import List, Optional

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from diagrams.scenario_check import check_scenario_yaml
from diagrams.typed_yaml import load_typed
from fileio import UserError
from maxq.domains.usar.task_config import TaskConfig
from systems.frontier_map import FrontierMapConfig
from systems.human_operator import HumanOperatorConfig
from systems.ins import InsConfig
from systems.map_visualizer import MapVisualizerConfig
from systems.executive import MaxqExecutiveConfig
from systems.fault_config import FaultConfig
from systems.mission_monitor import MissionMonitorConfig
from systems.move_controller_config import MoveControllerConfig
from systems.terrain_categorizer import CategorizerConfig
from systems.victim_sensor import VictimSensorConfig
from systems.wheel_sensors import WheelSensorsConfig
from worlds.headings import HEADINGS
from worlds.spec import read_user_text
from worlds.yaml_nodes import compose_yaml

SCENARIOS_FILE = Path(__file__).resolve().parent / "scenarios.yaml"


@dataclasses.dataclass
class RobotConfig:
    """One robot of the team (in YAML its ``number`` must be given)."""

    YAML_REQUIRED = ("number",)  # fields a scenario file must give (diagrams.scenario_check)

    # The robot's number: it starts on the world spec's cell holding this digit (1..9) and is
    # named ``robot<number>`` (model instance and port prefix).
    number: int = 1
    # Start heading: east (yaw 0), north (pi/2), west (pi) or south (-pi/2).
    heading: str = "east"

    @property
    def name(self) -> str:
        return f"robot{self.number}"


def _default_plant_config() -> MultibodyPlantConfig:
    # A 10 ms discrete step (the PD wheel servos need a discrete plant) with the convex "lagged"
    # approximation and point contact; docs/decisions/plant-step-10ms.md says why 10 ms.
    return MultibodyPlantConfig(time_step=0.01, discrete_contact_approximation="lagged",
                                contact_model="point", penetration_allowance=0.001)


def _default_victim_sensor() -> VictimSensorConfig:
    # The robots' victim sensor looks all around, as the cell-level task's sensor does (its
    # Victim Identification also takes silence from a neighbour cell as evidence): four cameras
    # on the four scanner frames (diagrams.rescue.ROBOT_VICTIM_FRAMES), 90 deg wide each, read
    # during SCAN sweeps every 1 s (rendering four label images is the costly part).
    return VictimSensorConfig(hfov=math.pi / 2, period=1.0)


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
    # The senses' terrain categorizer (its cell_size and num_rows come from the world).
    categorizer: CategorizerConfig = dataclasses.field(default_factory=CategorizerConfig)
    # The senses' victim sensor (one per robot, four cameras).
    victim_sensor: VictimSensorConfig = dataclasses.field(default_factory=_default_victim_sensor)

    # The mission (diagrams.mission.MakeMissionDiagram): the team's FrontierMap, ...
    frontier_map: FrontierMapConfig = dataclasses.field(default_factory=FrontierMapConfig)
    # ... the ground-truth MissionMonitor, ...
    monitor: MissionMonitorConfig = dataclasses.field(default_factory=MissionMonitorConfig)
    # ... the team map drawn in Meshcat (when meshcat is on), ...
    map_visualizer: MapVisualizerConfig = dataclasses.field(default_factory=MapVisualizerConfig)
    # ... with every robot's latest depth scan as a point cloud.
    point_clouds: bool = False
    # The MaxqExecutive (when the mission has a learner); its control_mode is the mission's.
    executive: MaxqExecutiveConfig = dataclasses.field(default_factory=MaxqExecutiveConfig)
    # The USAR task the executive runs (control_mode must equal the executive's).
    task: TaskConfig = dataclasses.field(default_factory=TaskConfig)
    # A scripted HumanOperator answering the executive's Human Control requests; None: the
    # operator ports are exported (no operator, or a person at diagrams.teleop).
    operator: Optional[HumanOperatorConfig] = None
    # Faults injected on purpose (systems.fault_config: a robot flipped, a motor dead or weak,
    # a sensor blind or noisy, INS drift, messages lost, a robot killed); none by default.
    faults: List[FaultConfig] = dataclasses.field(default_factory=list)
    # Run a world with cells no robot can reach or see from robot 1's start (refused when
    # false; diagrams.preflight.check_explorable); the metrics count them.
    allow_unreachable: bool = False

    @property
    def control_mode(self) -> str:
        """The mission's control mode: ``"autonomous"`` or ``"semi-autonomous"``."""
        return self.executive.control_mode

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
        self.executive.validate()
        self.task.validate()
        if self.task.control_mode != self.executive.control_mode:
            raise ValueError("Scenario.task.control_mode must equal "
                             f"Scenario.executive.control_mode, got {self.task.control_mode!r} "
                             f"and {self.executive.control_mode!r}")
        if self.operator is not None:
            self.operator.validate()
        for i, fault in enumerate(self.faults):
            fault.validate(numbers, f"Scenario.faults[{i}]")


def load_scenario(*, filename: Optional[str | os.PathLike] = None,
                  scenario_name: Optional[str] = None,
                  scenario_text: str = "{}", text_source: str = "scenario_text") -> Scenario:
    """Loads a Scenario in layers: defaults, then ``scenario_name`` of ``filename`` (default
    ``diagrams/scenarios.yaml`` when a name is given), then the YAML ``scenario_text``
    (``text_source`` names it in errors, e.g. ``--scenario-text``). Raises UserError."""
    result = Scenario()
    sources = []
    if scenario_name is not None or filename is not None:
        path = Path(filename) if filename is not None else SCENARIOS_FILE
        if not path.is_file():
            raise UserError(str(path), "is a folder; expected a scenario file" if path.is_dir()
                            else "no such scenario file")
        text = read_user_text(path)
        if scenario_name is not None:
            names = _top_level_keys(text, str(path))
            if scenario_name not in names:
                raise UserError(str(path), f"unknown scenario {scenario_name!r}; expected one "
                                           f"of {', '.join(map(str, names))}")
        check_scenario_yaml(text, str(path), Scenario, child_name=scenario_name)
        sources.append(str(path) + (f" ({scenario_name})" if scenario_name else ""))
        result = _load_layer(result, sources[-1], filename=str(path), child_name=scenario_name)
    check_scenario_yaml(scenario_text, text_source, Scenario)
    if scenario_text.strip() not in ("", "{}"):
        sources.append(text_source)
    result = _load_layer(result, text_source, data=scenario_text)
    try:
        result.validate()
    except ValueError as e:
        raise UserError(" + ".join(sources) or "the default scenario", str(e)) from None
    return result


def _load_layer(result: Scenario, source: str, **kwargs) -> Scenario:
    """One layer of :func:`load_scenario` (Drake's loader; what its schema check missed is a
    UserError naming ``source``)."""
    try:
        return load_typed(result, **kwargs)
    except (RuntimeError, ValueError, TypeError) as e:
        raise UserError(source, str(e)) from None


def _top_level_keys(text: str, source: str) -> list:
    node = compose_yaml(text, source)
    return [k.value for k, _ in node.value] if hasattr(node, "value") and isinstance(
        node.value, list) else []


def with_control_mode(scenario: Scenario, mode: str, *, operator: bool = False) -> Scenario:
    """A copy of ``scenario`` whose executive and task run in control ``mode``; with
    ``operator``, a semi-autonomous copy gets the scripted HumanOperator of the task's
    ``operator_delay_s`` and ``operator_steps`` (and an autonomous one none)."""
    human = scenario.operator
    if operator:
        human = (HumanOperatorConfig(delay_s=scenario.task.operator_delay_s,
                                     max_steps=scenario.task.operator_steps)
                 if mode == "semi-autonomous" else None)
    return dataclasses.replace(
        scenario, executive=dataclasses.replace(scenario.executive, control_mode=mode),
        task=dataclasses.replace(scenario.task, control_mode=mode), operator=human)


def scenario_names(filename: str | os.PathLike = SCENARIOS_FILE) -> list[str]:
    """The names of the scenarios in a scenario file (its top-level keys), in file order."""
    return _top_level_keys(read_user_text(filename), str(filename))
