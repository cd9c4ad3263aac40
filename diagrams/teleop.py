"""MakeTeleopDiagram: the mission diagram with a person at the keyboard.

Without an executive (no ``learner`` in the mission arguments): per robot a
:class:`systems.command_arbiter.CommandArbiter` sits in front of the robot's move controller; its ``autonomy_command`` is exported as ``robotK.command`` (what an executive would
drive; :func:`MakeTeleopSimulator` fixes it to idle when nothing drives it), its operator side
comes from one :class:`systems.teleop.MeshcatTeleop` for the whole team, which also drives the
FrontierMap's ``robotK.victim_tags``. The teleop's ``robotK.help_request`` inputs are exported
under that name (fixed to "no request" by :func:`MakeTeleopSimulator` when unconnected). Every
output of the mission diagram is exported again under its name, plus ``robotK.command_source``
(0 autonomy, 1 operator) and ``teleop_selected``.

With an executive (``learner=...``, and no scripted ``operator``): the mission's
:class:`systems.executive.MaxqExecutive` drives the robots through the mission's own
arbiters, and the teleop is their operator: its ``operator_command`` / ``operator_status`` go to
the mission's ``robotK.operator_command`` / ``robotK.operator_status`` inputs, its
``robotK.victim_tags`` (the person's "Tag victim ahead") to the mission's
``robotK.operator_victim_tags`` (the FrontierMap's second tag input, beside the executive's
tags), and it reads the executive's ``robotK.help_request`` outputs (shown in Meshcat until the
person takes the robot).
Start the teleop with ``TeleopConfig(initial_human=False)`` then.

The teleop obeys only its own page: unless a ``click_source`` is given, a
:class:`systems.teleop_proxy.TeleopProxy` in front of the Meshcat serves the page at
:attr:`TeleopDiagram.url` (loopback, with a per-run token) and the teleop counts only the clicks
of pages it admitted (:attr:`TeleopDiagram.controls`); other clients are refused and logged.
Call :meth:`TeleopDiagram.close` when done.
"""

from __future__ import annotations

import dataclasses

from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder

from diagrams.mission import LocalMeshcat, MakeMissionDiagram, MissionDiagram
from diagrams.rescue import MakeSimulator
from diagrams.scenario import Scenario
from systems.command_arbiter import CommandArbiter, HelpReason, help_request
from systems.teleop import MeshcatTeleop
from systems.teleop_state import TeleopConfig
from systems.teleop_proxy import TeleopProxy


@dataclasses.dataclass
class TeleopDiagram:
    """What :func:`MakeTeleopDiagram` built."""

    diagram: Diagram
    mission: MissionDiagram
    teleop: MeshcatTeleop
    arbiters: dict  # robot name -> CommandArbiter
    meshcat: Meshcat
    controls: object  # what the teleop reads keys from (the proxy's AuthorisedControls)
    proxy: TeleopProxy | None = None  # None when the diagram was given a click_source

    @property
    def url(self) -> str:
        """The URL of the teleop's page (with its token), to open in a browser."""
        return self.proxy.url if self.proxy is not None else self.meshcat.web_url()

    def close(self) -> None:
        """Stops the proxy (the page's websocket closes)."""
        if self.proxy is not None:
            self.proxy.close()

    @property
    def robots(self):
        """Robot name -> :class:`diagrams.robot.RobotSystems`."""
        return self.mission.robots

    @property
    def spec(self):
        return self.mission.spec

    def teleop_state(self, root_context):
        """The teleop's :class:`systems.teleop.TeleopState` in ``root_context``."""
        return self.teleop.get_teleop_state(self.teleop.GetMyContextFromRoot(root_context))

    def write_metrics(self, root_context, out_dir, **kwargs):
        """``metrics.json`` and ``timeseries.csv`` exactly as missions write them
        (:meth:`diagrams.mission.MissionDiagram.write_metrics`)."""
        return self.mission.write_metrics(root_context, out_dir, **kwargs)


def MakeTeleopDiagram(*, scenario: Scenario, meshcat: Meshcat | None = None,
                      teleop: TeleopConfig | None = None, click_source=None,
                      learner=None) -> TeleopDiagram:
    """The mission diagram of ``scenario`` driven by a :class:`MeshcatTeleop` in ``meshcat`` (a
    localhost Meshcat is made when none is given), whose clicks come through a
    :class:`TeleopProxy` (see the module docstring). ``click_source``: what the teleop reads keys
    from and draws in instead (a stand-in with Meshcat's button methods, for tests; no proxy).
    ``learner``: as for :func:`diagrams.mission.MakeMissionDiagram` (an executive drives the
    robots and the person answers its help requests)."""
    if meshcat is None:
        meshcat = LocalMeshcat()
    mission = MakeMissionDiagram(scenario=scenario, meshcat=meshcat, learner=learner)
    names = list(mission.robots)
    builder = DiagramBuilder()
    inner = builder.AddNamedSystem("mission", mission.diagram)
    detections = inner.GetOutputPort(f"{names[0]}.victim_detections").size()
    proxy = TeleopProxy(meshcat) if click_source is None else None
    controls = proxy.controls if proxy is not None else click_source
    try:
        op = builder.AddNamedSystem("teleop", MeshcatTeleop(
            controls, names, cell_size=mission.spec.cell_size, num_rows=mission.spec.height,
            config=teleop, detection_size=detections))
    except BaseException:
        if proxy is not None:
            proxy.close()
        raise
    arbiters = {}
    consumed = set()  # inner inputs the teleop diagram connects
    for name in names:
        for signal in ("status", "ins_pose", "victim_detections"):
            builder.Connect(inner.GetOutputPort(f"{name}.{signal}"),
                            op.GetInputPort(f"{name}.{signal}"))
        if mission.executive is not None:
            # The mission's executive drives the robots through its own arbiters; the person
            # is their operator and answers the executive's help requests. The executive's
            # victim tags feed the map's robotK.victim_tags; the person's go to its
            # robotK.operator_victim_tags (own serials, scored alike by the monitor).
            for signal in ("operator_command", "operator_status"):
                builder.Connect(op.GetOutputPort(f"{name}.{signal}"),
                                inner.GetInputPort(f"{name}.{signal}"))
                consumed.add(f"{name}.{signal}")
            builder.Connect(op.GetOutputPort(f"{name}.victim_tags"),
                            inner.GetInputPort(f"{name}.operator_victim_tags"))
            consumed.add(f"{name}.operator_victim_tags")
            builder.Connect(inner.GetOutputPort(f"{name}.help_request"),
                            op.GetInputPort(f"{name}.help_request"))
            continue
        arb = arbiters[name] = builder.AddNamedSystem(f"{name}.command_arbiter",
                                                      CommandArbiter())
        builder.ExportInput(arb.GetInputPort("autonomy_command"), f"{name}.command")
        builder.Connect(op.GetOutputPort(f"{name}.operator_command"),
                        arb.GetInputPort("operator_command"))
        builder.Connect(op.GetOutputPort(f"{name}.operator_status"),
                        arb.GetInputPort("operator_status"))
        builder.Connect(arb.GetOutputPort("command"), inner.GetInputPort(f"{name}.command"))
        builder.Connect(op.GetOutputPort(f"{name}.victim_tags"),
                        inner.GetInputPort(f"{name}.victim_tags"))
        consumed |= {f"{name}.command", f"{name}.victim_tags"}
        builder.ExportInput(op.GetInputPort(f"{name}.help_request"), f"{name}.help_request")
        builder.ExportOutput(arb.GetOutputPort("source"), f"{name}.command_source")
    for i in range(inner.num_input_ports()):
        port = inner.get_input_port(i)
        if port.get_name() not in consumed:
            builder.ExportInput(port, port.get_name())
    for i in range(inner.num_output_ports()):
        builder.ExportOutput(inner.get_output_port(i), inner.get_output_port(i).get_name())
    builder.ExportOutput(op.GetOutputPort("selected"), "teleop_selected")
    diagram = builder.Build()
    diagram.set_name("teleop_mission")
    return TeleopDiagram(diagram=diagram, mission=mission, teleop=op, arbiters=arbiters,
                         meshcat=meshcat, controls=controls, proxy=proxy)


def MakeTeleopSimulator(*, teleop: TeleopDiagram, scenario: Scenario) -> Simulator:
    """A Simulator of ``teleop.diagram`` (:func:`diagrams.rescue.MakeSimulator`: the scenario's
    SimulatorConfig, unconnected ``robotK.command`` inputs idle) whose unconnected
    ``robotK.help_request`` inputs are fixed to "no request"."""
    executive = teleop.mission.executive is not None
    simulator = MakeSimulator(rescue=teleop, scenario=scenario, idle_commands=not executive)
    context = simulator.get_mutable_context()
    for name in teleop.robots:
        if not teleop.diagram.HasInputPort(f"{name}.help_request"):
            continue  # connected to the mission's executive
        port = teleop.diagram.GetInputPort(f"{name}.help_request")
        if not port.HasValue(context):
            port.FixValue(context, help_request(0, HelpReason.NONE))
    return simulator


__all__ = ["MakeTeleopDiagram", "MakeTeleopSimulator", "TeleopDiagram"]
