"""The faults of a Scenario wired into the rescue diagram: :func:`AddFaultSchedule`.

Adds one :class:`~systems.fault_schedule.FaultSchedule` for ``Scenario.faults`` and connects it
to the faulted robots' wheel drives (``motor_gains``), INS (``drift``), range scanners and
victim sensor (``fault``), and, for flips, to the plant's applied-force input; it reads their
ground-truth poses and move controllers. Each faulted robot's ``comms`` output is exported as
``robotK.comms`` and its ScanAssembler's ``untrusted_scan`` as ``robotK.untrusted_scan``
(:func:`diagrams.mission.MakeMissionDiagram` connects both to the FrontierMap: no data from a
failed scanner, no message from a silenced robot, reaches the team map).
With no faults nothing is added, so a mission without faults is the mission it always was.
"""

from __future__ import annotations

from systems.fault_schedule import FaultSchedule
from worlds.spec import Terrain

SENSOR_KINDS = ("scanner_blind", "scanner_noisy", "victim_blind", "victim_noisy")


def AddFaultSchedule(builder, plant, *, scenario, spec, robots: dict, senses: dict,
                     instances: dict) -> FaultSchedule | None:
    """Adds and wires the FaultSchedule of ``scenario.faults`` (None when there are none).
    ``robots``: name -> :class:`~diagrams.robot.RobotSystems`; ``senses``: name ->
    :class:`~diagrams.senses.RobotSenses` (may be empty when the scenario has no senses, then
    sensor faults are refused); ``instances``: name -> model instance."""
    if not scenario.faults:
        return None
    pairs = [(f"robot{f.robot}", f) for f in scenario.faults]
    for i, (name, fault) in enumerate(pairs):
        if fault.kind in SENSOR_KINDS and name not in senses:
            raise ValueError(f"Scenario.faults[{i}]: a {fault.kind} needs the robots' senses "
                             "(Scenario.senses, on in every mission)")
        if fault.trigger in ("scan", "primitive") and robots[name].move_controller is None:
            raise ValueError(f"Scenario.faults[{i}]: trigger {fault.trigger} needs the robot's "
                             "move controller")
    terrain = spec.terrain_grid()
    rubble = [(int(r), int(c)) for r, c in zip(*(terrain == int(Terrain.CLIMBABLE)).nonzero())]
    chassis = {name: plant.GetBodyByName("chassis", instances[name]).index()
               for name in robots}
    schedule = builder.AddNamedSystem("fault_schedule", FaultSchedule(
        list(robots), pairs, grid=spec.grid, rubble_cells=rubble, chassis_bodies=chassis))
    for name, robot in robots.items():
        builder.Connect(robot.ground_truth.GetOutputPort("ground_truth_pose"),
                        schedule.GetInputPort(f"{name}.ground_truth_pose"))
        if robot.move_controller is not None:
            for signal in ("status", "scanning"):
                builder.Connect(robot.move_controller.GetOutputPort(signal),
                                schedule.GetInputPort(f"{name}.{signal}"))
    for name in sorted({name for name, _ in pairs}, key=list(robots).index):
        _connect_robot(builder, schedule, name, robots[name], senses.get(name))
    if any(f.kind == "flip" for _, f in pairs):
        builder.Connect(schedule.GetOutputPort("spatial_forces"),
                        plant.get_applied_spatial_force_input_port())
    return schedule


def _connect_robot(builder, schedule, name: str, robot, senses) -> None:
    """The fault signals of one faulted robot to its systems; its ``comms`` exported."""
    out = schedule.GetOutputPort
    builder.Connect(out(f"{name}.motor_gains"), robot.wheel_drive.GetInputPort("motor_gains"))
    builder.Connect(out(f"{name}.ins_drift"), robot.ins.GetInputPort("drift"))
    if senses is not None:
        for _, scanner in senses.scanners:
            builder.Connect(out(f"{name}.scanner_fault"), scanner.GetInputPort("fault"))
        builder.Connect(out(f"{name}.scanner_fault"),
                        senses.assembler.GetInputPort("scanner_fault"))
        builder.ExportOutput(senses.assembler.GetOutputPort("untrusted_scan"),
                             f"{name}.untrusted_scan")
        builder.Connect(out(f"{name}.victim_fault"), senses.victim_sensor.GetInputPort("fault"))
    builder.ExportOutput(out(f"{name}.comms"), f"{name}.comms")


__all__ = ["AddFaultSchedule"]
