"""ScanAssembler: the rotating scan's depth images (thesis section 3.1.4).

The P3AT has no pan-tilt unit, so the move controller's SCAN primitive rotates the whole robot
through the +-10 deg field of view, sweeping past (or, stop-and-go, holding still at) the centre
of each of its twenty 1 deg bins (-9.5, -8.5, ..., +9.5 deg; step ``k`` = 0..19) as it outputs
``scan_capture = [k]`` (``[-1]`` otherwise). At the first poll that sees a step not yet
captured, this system reads the four :class:`~systems.range_scanner.RangeScanner` outputs and the
INS pose and stores them in its discrete state. Only then are the depth strips rendered: a mission
renders 4 x 20 strips per scan, not every simulation step.

The thesis writes "+-10 degrees ... scanning at each degree ... 20 x 100": one column per degree
of the 20 deg field of view, so the images here are 20 x 100 (``ScanConfig.num_steps``), the
columns sampled at the bin centres (symmetric about the heading). Column ``k`` of the image of
direction ``d`` (row of the stored array) is the range profile of scanner ``d`` at step ``k``,
tagged with the INS pose of that capture.

A scan starts when ``scan_capture`` changes to 0 from anything else and is complete when every
step has been captured. A SCAN that ends before (the sweep stopped by a wall, a teammate or
rubble: the move controller's stuck detection) finishes the scan with the steps captured so far
when the controller signals the end (``scan_capture`` = [``SCAN_END``]): it gets its serial like
a complete one, with ``complete = False``, and the categorizer reads the cells those steps saw.
A SCAN preempted by another command leaves an unfinished scan (serial 0).

The scan's type and the state-vector codec are in :mod:`systems.depth_scan`; the same scan with
the robot posed kinematically (for tables and calibration) is :mod:`systems.kinematic_scan`; a
robot's whole sensing wiring is :func:`diagrams.senses.AddRobotSenses`.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem
from pydrake.systems.primitives import Multiplexer

from models.p3at import POSE_SIZE, SCANNER_DIRECTIONS
from systems.depth_scan import (
    CAPTURING,
    COMPLETED,
    LAST_K,
    NUM_DIRECTIONS,
    T_END,
    T_START,
    DepthScan,
    ScanConfig,
    decode_scan_state,
    initial_scan_state,
    state_layout,
)
from systems.primitives import SCAN_END
from systems.range_scanner import AddRangeScanners


class ScanAssembler(LeafSystem):
    """Collects the four scanners at each capture step of a SCAN into per-direction depth images.

    .. pydrake_system::

        name: ScanAssembler
        input_ports:
        - scan_capture
        - ins_pose
        - ranges_front
        - ranges_left
        - ranges_back
        - ranges_right
        - teammate_poses (when num_teammates > 0)
        - scanner_fault (optional)
        output_ports:
        - depth_scan
        - scan_count
        - untrusted_scan

    ``scan_capture``: [k], the capture step the move controller is settled at (0..num_steps-1),
    [``SCAN_END``] when a SCAN ends, or [-1]. ``ins_pose``: [x, y, z (m), roll, pitch, yaw (rad)] of the chassis (the INS
    estimate). ``ranges_<direction>``: num_rays ranges (m) from the RangeScanners.
    ``teammate_poses``: [x, y, z (m), roll, pitch, yaw (rad)] of each of the ``num_teammates``
    other robots (their INS estimates, as the team radio shares them), stored with each capture
    (:attr:`DepthScan.teammates`). ``depth_scan``: the latest :class:`DepthScan` (abstract; the
    one being captured while a SCAN runs). ``scan_count``: [number of finished scans] (complete, or
    ended early with some steps captured). ``scanner_fault`` (optional, from
    :class:`~systems.fault_schedule.FaultSchedule`): [mode, noise] of the scanners' fault; a
    scan with a step captured while it is not OK is *untrusted*: ``untrusted_scan`` is [the
    serial of the latest finished untrusted scan] (0: none), which the team map refuses.

    State (discrete): one vector of the ranges and poses of every step, the captured flags and
    [scans completed, capturing, last step seen, first and last capture time]; and [the
    current scan is untrusted, the latest untrusted serial]. The ranges inputs
    are evaluated (and the strips rendered) only inside the poll update at a new capture step.
    A forced discrete update runs the same poll (used by kinematic scans, see
    :func:`capture_kinematic_scan`).
    """

    def __init__(self, config: ScanConfig | None = None, *, num_teammates: int = 0):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else ScanConfig()
        config.validate()
        if int(num_teammates) != num_teammates or num_teammates < 0:
            raise ValueError(f"ScanAssembler: num_teammates must be an integer >= 0, "
                             f"got {num_teammates!r}")
        self._num_teammates = int(num_teammates)
        self._layout = state_layout(config, self._num_teammates)
        self._state_index = self.DeclareDiscreteState(
            initial_scan_state(config, self._num_teammates))
        self._capture_input = self.DeclareVectorInputPort("scan_capture", 1)
        self._pose_input = self.DeclareVectorInputPort("ins_pose", POSE_SIZE)
        self._ranges_inputs = [
            self.DeclareVectorInputPort(f"ranges_{d}", config.num_rays)
            for d in SCANNER_DIRECTIONS]
        self._teammates_input = self.DeclareVectorInputPort(
            "teammate_poses", POSE_SIZE * self._num_teammates) if self._num_teammates else None
        self._fault_input = self.DeclareVectorInputPort("scanner_fault", 2)
        self._trust_index = self.DeclareDiscreteState(np.zeros(2))
        self.DeclarePeriodicDiscreteUpdateEvent(config.poll_period, 0.0, self._poll)
        self.DeclareForcedDiscreteUpdateEvent(self._poll)
        state_ticket = {self.discrete_state_ticket(self._state_index)}
        self.DeclareAbstractOutputPort(
            "depth_scan", lambda: Value[object](DepthScan.empty(config, self._num_teammates)),
            self._calc_scan,
            prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort(
            "scan_count", BasicVector(1), self._calc_count, prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort(
            "untrusted_scan", BasicVector(1),
            lambda context, out: out.SetAtIndex(
                0, context.get_discrete_state(self._trust_index).get_value()[1]),
            prerequisites_of_calc={self.discrete_state_ticket(self._trust_index)})

    @property
    def config(self) -> ScanConfig:
        return dataclasses.replace(self._config)

    def ranges_input(self, direction: str):
        """The ``ranges_<direction>`` input port."""
        return self._ranges_inputs[SCANNER_DIRECTIONS.index(direction)]

    def _poll(self, context, discrete_state):
        cfg, lay = self._config, self._layout
        k = int(round(float(self._capture_input.Eval(context)[0])))
        current = context.get_discrete_state(self._state_index).get_value()
        if k == SCAN_END:
            m = lay["meta"].start
            if current[m + CAPTURING] and np.any(current[lay["captured"]] > 0):
                x = current.copy()  # the SCAN ended early: finish it with what it captured
                x[m + COMPLETED] += 1.0
                x[m + CAPTURING] = 0.0
                x[m + LAST_K] = -1.0
                discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)
                self._finish_trust(context, discrete_state, x[m + COMPLETED])
                return EventStatus.Succeeded()
            return EventStatus.DidNothing()
        if k < 0 and current[lay["meta"].start + LAST_K] < 0:
            # Idle: nothing changes. (DidNothing lets the Simulator skip copying the state
            # and invalidating what depends on it, when no other update is due then.)
            return EventStatus.DidNothing()
        x = current.copy()
        meta = x[lay["meta"]]
        if k >= cfg.num_steps:
            raise ValueError(f"scan_capture step {k} is out of range; this ScanAssembler has "
                             f"num_steps = {cfg.num_steps} (steps 0..{cfg.num_steps - 1})")
        last_k = int(meta[LAST_K])
        captured = x[lay["captured"]]
        if k == 0 and last_k != 0:  # a new scan begins
            captured[:] = 0.0
            x[lay["ranges"]] = np.nan
            x[lay["poses"]] = np.nan
            x[lay["teammates"]] = np.nan
            meta[CAPTURING] = 1.0
            meta[T_START] = context.get_time()
            meta[T_END] = np.nan
            self._mark_trust(context, discrete_state, new_scan=True)
        if meta[CAPTURING] and k >= 0 and not captured[k]:
            ranges = x[lay["ranges"]].reshape(NUM_DIRECTIONS, cfg.num_steps, cfg.num_rays)
            for d, port in enumerate(self._ranges_inputs):
                ranges[d, k] = port.Eval(context)
            x[lay["ranges"]] = ranges.reshape(-1)
            poses = x[lay["poses"]].reshape(cfg.num_steps, POSE_SIZE)
            poses[k] = self._pose_input.Eval(context)
            x[lay["poses"]] = poses.reshape(-1)
            if self._teammates_input is not None:
                mates = x[lay["teammates"]].reshape(cfg.num_steps, -1)
                mates[k] = self._teammates_input.Eval(context)
                x[lay["teammates"]] = mates.reshape(-1)
            captured[k] = 1.0
            meta[T_END] = context.get_time()
            self._mark_trust(context, discrete_state)
            if np.all(captured > 0):
                meta[COMPLETED] += 1.0
                meta[CAPTURING] = 0.0
                self._finish_trust(context, discrete_state, meta[COMPLETED])
        meta[LAST_K] = k
        x[lay["captured"]] = captured
        x[lay["meta"]] = meta
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)
        return EventStatus.Succeeded()

    def _mark_trust(self, context, discrete_state, *, new_scan: bool = False) -> None:
        """A new scan starts trusted; a step captured with the scanners faulted (the
        ``scanner_fault`` input, when connected) makes it untrusted."""
        if not self._fault_input.HasValue(context):
            return
        trust = discrete_state.get_mutable_vector(self._trust_index)
        if new_scan:
            trust.SetAtIndex(0, 0.0)
        elif self._fault_input.Eval(context)[0] != 0.0:
            trust.SetAtIndex(0, 1.0)

    def _finish_trust(self, context, discrete_state, serial: float) -> None:
        """Scan ``serial`` finished: if untrusted, it is the latest untrusted serial."""
        if not self._fault_input.HasValue(context):
            return
        trust = discrete_state.get_mutable_vector(self._trust_index)
        if trust.GetAtIndex(0):
            trust.SetAtIndex(1, float(serial))

    def _calc_scan(self, context, output):
        output.set_value(self.scan_from_state(
            context.get_discrete_state(self._state_index).get_value()))

    def scan_from_state(self, x: np.ndarray) -> DepthScan:
        """Decodes this system's discrete state vector into a :class:`DepthScan`."""
        return decode_scan_state(x, self._config, self._num_teammates)

    def _calc_count(self, context, output):
        x = context.get_discrete_state(self._state_index).get_value()
        output.SetAtIndex(0, x[self._layout["meta"].start + COMPLETED])


def AddRotatingScan(*, builder, plant, scene_graph, model_instance, renderer_name: str,
                    scan_capture_port, ins_pose_port, scanner=None, scan: ScanConfig | None = None,
                    seed: int = 0, stream: int = 0, teammate_pose_ports=()):
    """Adds one robot's four range scanners and its ScanAssembler, connected to the move
    controller's ``scan_capture`` output port and the INS ``ins_pose`` output port, and (through
    a Multiplexer) to the teammates' ``ins_pose`` ports ``teammate_pose_ports``.

    Returns (list of (RgbdSensor, RangeScanner) front/left/back/right, ScanAssembler). The robot's
    renderer must come from :func:`systems.range_scanner.AddSensorRenderers`."""
    pairs = AddRangeScanners(builder=builder, plant=plant, scene_graph=scene_graph,
                             model_instance=model_instance, renderer_name=renderer_name,
                             config=scanner, seed=seed, stream=stream)
    teammate_pose_ports = list(teammate_pose_ports)
    assembler = builder.AddSystem(ScanAssembler(scan, num_teammates=len(teammate_pose_ports)))
    name = plant.GetModelInstanceName(model_instance)
    assembler.set_name(f"{name}.scan_assembler")
    if teammate_pose_ports:
        mux = builder.AddSystem(Multiplexer([POSE_SIZE] * len(teammate_pose_ports)))
        mux.set_name(f"{name}.teammate_poses")
        for i, port in enumerate(teammate_pose_ports):
            builder.Connect(port, mux.get_input_port(i))
        builder.Connect(mux.get_output_port(0), assembler.GetInputPort("teammate_poses"))
    for (_, scanner_system), direction in zip(pairs, SCANNER_DIRECTIONS):
        builder.Connect(scanner_system.get_output_port(0), assembler.ranges_input(direction))
    if scan_capture_port is not None:
        builder.Connect(scan_capture_port, assembler.GetInputPort("scan_capture"))
    if ins_pose_port is not None:
        builder.Connect(ins_pose_port, assembler.GetInputPort("ins_pose"))
    return pairs, assembler
