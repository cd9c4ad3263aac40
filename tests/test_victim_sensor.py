"""VictimSensor: detection versus distance, occlusion by a wall, decoy false alarms, seeds."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I

from systems.kinematic_scan import KinematicScanRig
from systems.victim_sensor import (
    PART_LABEL_BASE,
    AddVictimSensor,
    LabelVictimParts,
    VictimSensor,
    VictimSensorConfig,
    decode_detections,
)
from worlds.sdf import AddWorld
from worlds.spec import parse_world_spec

# A corridor of five cells: robot positions in columns 0..3, a victim in column 4.
CORRIDOR = parse_world_spec("""name: victim_corridor
cell_size: 0.6
wall_height: 1.0
floor: |
  ###########
  #1 . . . v#
  ###########
""")
# The same with a wall between columns 2 and 3.
WALLED = parse_world_spec("""name: victim_walled
cell_size: 0.6
wall_height: 1.0
floor: |
  ###########
  #1 . .#. v#
  ###########
""")
DECOY = parse_world_spec("""name: decoy_corridor
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 . x#
  #######
""")


def _rig(spec, config=None, seed=0):
    def add(builder, plant, scene_graph, robot, renderer):
        return AddVictimSensor(builder=builder, plant=plant, scene_graph=scene_graph,
                               model_instance=robot, renderer_name=renderer, config=config,
                               seed=seed, stream=1)
    return KinematicScanRig(spec, add_systems=add, seed=seed)


def _look(rig, col, yaw=0.0, times=1):
    _, sensor = rig.extra
    context = sensor.GetMyMutableContextFromRoot(rig.context)
    x, y = rig.spec.cell_center(0, col)
    sensor.GetInputPort("ins_pose").FixValue(context, rig.place(x, y, yaw))
    out = []
    for _ in range(times):
        sensor.ExecuteForcedEvents(context)
        _, detections = decode_detections(sensor.GetOutputPort("detections").Eval(context))
        sources = np.asarray(sensor.GetOutputPort("ground_truth_sources").Eval(context))
        out.append((detections, sources))
    return out


@pytest.fixture(scope="module")
def corridor():
    return _rig(CORRIDOR)


def test_certainty_falls_and_location_error_grows_with_distance(corridor):
    victim = np.array([*CORRIDOR.cell_center(0, 4), 0.06])
    stats = {}
    for col in (3, 2, 1):
        looks = _look(corridor, col, times=12)
        assert all(len(d) == 1 and s[2] == 1.0 and (s[0], s[1]) == (0, 4) for d, s in looks)
        assert all(2 <= d[0]["parts"] <= 8 for d, _ in looks)  # head, torso, limbs
        errors = [np.linalg.norm(np.array([d[0]["x"], d[0]["y"], d[0]["z"]]) - victim)
                  for d, _ in looks]
        stats[col] = (looks[0][0][0]["certainty"], looks[0][0][0]["range"], np.mean(errors))
    (c3, r3, e3), (c2, r2, e2), (c1, r1, e1) = stats[3], stats[2], stats[1]
    assert r3 < r2 < r1
    assert c3 > c2 > c1 > 0.5
    assert e1 > e3 and e2 > 0  # noise grows with distance (std = 0.05 m per m, per axis)
    assert e1 < 0.05 * r1 * 3 + 0.15


def test_out_of_range_and_behind_the_robot_nothing_is_seen(corridor):
    far = _rig(CORRIDOR, VictimSensorConfig(max_range=1.0))
    assert _look(far, 1)[0][0] == []
    assert _look(corridor, 3, yaw=math.pi)[0][0] == []  # facing away


def test_a_wall_occludes_the_victim():
    walled = _rig(WALLED)
    assert _look(walled, 1)[0][0] == []
    assert _look(walled, 2)[0][0] == []
    # Past the wall (column 3) the victim is seen again.
    (detections, sources), = _look(walled, 3)
    assert len(detections) == 1 and sources[2] == 1.0


@pytest.mark.parametrize("rate", [0.0, 0.3, 1.0])
def test_decoys_raise_false_alarms_at_the_configured_rate(rate):
    cfg = VictimSensorConfig(false_alarm_rate=rate)
    rig = _rig(DECOY, cfg)
    looks = _look(rig, 1, times=60)
    alarms = [d for d, _ in looks if d]
    fraction = len(alarms) / len(looks)
    assert fraction == pytest.approx(rate, abs=0.15 if 0 < rate < 1 else 0.0)
    lo, hi = cfg.false_alarm_certainty
    for d in alarms:
        assert lo <= d[0]["certainty"] <= hi
    for _, sources in looks:
        if sources[0] >= 0:
            assert sources[2] == 0.0 and (sources[0], sources[1]) == (0, 2)


def test_detections_are_deterministic_under_a_seed():
    a = [d for d, _ in _look(_rig(CORRIDOR, seed=4), 2, times=3)]
    b = [d for d, _ in _look(_rig(CORRIDOR, seed=4), 2, times=3)]
    c = [d for d, _ in _look(_rig(CORRIDOR, seed=5), 2, times=3)]
    assert a == b
    assert a != c


def test_periodic_updates_in_a_simulation(corridor):
    """The sensor alone in a Simulator, fed a synthetic image whose every trace hits the
    victim's body at 1 m: it updates every period and reports the victim each time."""
    cfg = VictimSensorConfig(period=0.25, traces_horizontal=8, traces_vertical=6)
    sensor = VictimSensor({20000: ("victim", 0, 4, "head"), 20001: ("victim", 0, 4, "torso")},
                          RigidTransform(), cfg, seed=1)
    labels = ImageLabel16I(8, 6)
    np.asarray(labels.mutable_data)[:] = 20001
    np.asarray(labels.mutable_data)[:2] = 20000
    depth = ImageDepth32F(8, 6)
    np.asarray(depth.mutable_data)[:] = 1.0
    simulator = Simulator(sensor)
    context = simulator.get_mutable_context()
    sensor.GetInputPort("label_image").FixValue(context, labels)
    sensor.GetInputPort("depth_image").FixValue(context, depth)
    sensor.GetInputPort("ins_pose").FixValue(context, np.zeros(6))
    times = []
    for t_end in (0.1, 0.3, 0.6, 1.1):
        simulator.AdvanceTo(t_end)
        t, detections = decode_detections(sensor.GetOutputPort("detections").Eval(context))
        times.append(t)
        assert len(detections) == 1 and detections[0]["range"] == pytest.approx(1.0, abs=0.01)
        assert detections[0]["parts"] == 2
    assert times == pytest.approx([0.0, 0.25, 0.5, 1.0])


@pytest.mark.parametrize("field, value", [("hfov", 4.0), ("traces_vertical", 0),
                                          ("false_alarm_rate", 1.5), ("max_range", 0.0)])
def test_config_errors_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        VictimSensorConfig(**{field: value}).validate()


def test_victim_parts_get_their_own_labels_once():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    AddWorld(plant, DECOY)
    first = LabelVictimParts(plant, scene_graph)
    assert first == LabelVictimParts(plant, scene_graph)
    assert min(first) == PART_LABEL_BASE and len(set(first)) == len(first)
    assert {kind for kind, *_ in first.values()} == {"decoy"}
    assert {(row, col) for _, row, col, _ in first.values()} == {(0, 2)}
