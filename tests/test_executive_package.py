"""The executive package's contracts without physics: the port block lists the real ports, a
copy of the state never changes its original, every phase has a handler, and the replayed team
runs no primitive before a robot's first step."""

import copy
import re

import pytest

from maxq.domains.usar.experiments import make_learner
from maxq.domains.usar.interface import Outcome, Primitive as TaskPrimitive
from maxq.domains.usar.task_config import TaskConfig
from systems.executive import ExecutiveState, MaxqExecutive, Phase
from systems.executive.phases import PhaseMachine
from systems.replay_interface import NeedPrimitive, ReplayRescue, replay_team
from worlds.spec import parse_world_spec

ROOM = parse_world_spec("""name: package_room
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 . .#
  #     #
  #. . 2#
  #######
""")


def _executive(robots=("robot1",)):
    return MaxqExecutive(ROOM, list(robots), make_learner("maxq"), cell_size=0.6,
                         num_rows=ROOM.height)


def test_the_port_block_lists_the_ports_of_robot1_and_the_team():
    exe = _executive()
    block = MaxqExecutive.__doc__.split(".. pydrake_system::")[1].split("\n\n    Per")[0]
    listed = {name.split(" ")[0] for name in re.findall(r"- (\S+(?: \(optional\))?)", block)}
    listed.discard("...")
    inputs = {exe.get_input_port(i).get_name() for i in range(exe.num_input_ports())}
    outputs = {exe.get_output_port(i).get_name() for i in range(exe.num_output_ports())}
    assert listed == inputs | outputs
    assert [p.get_name() for p in exe.command_outputs] == ["robot1.command"]
    assert exe.robot_inputs[0].ins_pose.get_name() == "robot1.ins_pose"


def test_a_copy_of_the_state_never_changes_its_original():
    exe = _executive(("robot1", "robot2"))
    s = exe.get_state(exe.CreateDefaultContext())
    before = dict(vars(s))
    twin = copy.deepcopy(s)
    assert vars(s) == before and all(vars(s)[k] is v for k, v in before.items())
    assert twin.team is s.team and twin.runs[0] is not s.runs[0]  # shared until changed
    ticket = object()
    twin.own(ticket)
    team = twin.team
    twin.own(ticket)  # once per update
    assert twin.team is team and team is not s.team
    twin.team.map.record_class(0, 1, 1, 0)
    twin.runs[0].phase = Phase.WAIT
    assert s.team.map.view(0).class_at(1, 1) != 0 and s.runs[0].phase == Phase.IDLE
    assert isinstance(twin, ExecutiveState) and twin.learner is not None


def test_every_phase_but_done_has_a_handler():
    machine = _executive().machine
    assert isinstance(machine, PhaseMachine)
    assert set(machine._handlers) == set(Phase) - {Phase.DONE}


def test_a_replayed_team_runs_no_primitive_before_a_robots_first_step():
    fresh = ReplayRescue(ROOM, [(0, 0, 0)])
    assert fresh.execute(0, TaskPrimitive.SCAN) == Outcome.DISABLED  # not begun: not run
    fresh.spend(0, 3.0)  # no wait either
    team = replay_team(ROOM, [(0, 0, 0), (1, 2, 0)], config=TaskConfig(bump_marks="edge"))
    # Now every robot's first step has begun: its SCAN waits for the 3D robot.
    team.iface.begin_pass(1)
    with pytest.raises(NeedPrimitive) as need:
        team.iface.execute(1, TaskPrimitive.SCAN)
    assert need.value.primitive == TaskPrimitive.SCAN
