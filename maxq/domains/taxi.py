"""Dietterich's Taxi domain and the fuel Taxi of the thesis's section 2.2.2, with their MAXQ graph.

Description:
    A 5x5 grid with walls (Gymnasium's map) and four depots R (0,0), G (0,4), Y (4,0), B (4,3)
    (row, column; row 0 is the top). A passenger waits at one depot and wants to go to another.
    The taxi must drive to the passenger, pick it up, drive to the destination and put it down.
    In the fuel variant each move burns one unit of fuel and the taxi can refill at the
    station F.

Action space (ids match Gymnasium's Taxi): 0 south, 1 north, 2 east, 3 west, 4 pickup,
    5 putdown; the fuel variant adds 6 fillup.

Observation space (integers, mixed radix, first factor most significant):
    ``((row * 5 + col) * 5 + passenger) * 4 + destination`` (Gymnasium's ``TaxiEnv.encode``),
    passenger 0..3 = at depot R/G/Y/B, 4 = in the taxi; the fuel variant appends the fuel level
    ``* (capacity + 1) + fuel``. 500 states (6500 with fuel capacity 12).

Starting state: taxi uniform over the 25 cells, passenger at a uniform depot, destination a
    uniform *other* depot (or any depot with ``passenger_may_start_at_destination``), fuel uniform
    in [``start_fuel_min``, ``start_fuel_max``]: 300 start states (2400 with fuel).

Rewards: -1 per action; +20 for delivering (the putdown step itself); -10 for an illegal pickup
    or putdown; fuel variant: a move with an empty tank gets -20 and ends the episode; fillup
    away from F is a wasted -1 step.

Stochastic Taxi (``stochastic=True``, Dietterich 2000, section 7.1): a move goes where intended
    with probability 0.8 and otherwise to the left or the right of it, 0.1 each (a move into a
    wall leaves the taxi where it is). Value iteration's optimum over the 300 start states is
    3.95 (-2.05 for stochastic fuel Taxi).

Episode end: termination on delivery (and on running out of fuel); no truncation here (add a
    horizon with ``TabularMDP(..., horizon=...)``).

Arguments: :class:`TaxiConfig`.

MAXQ graph (Dietterich 2000, Figure 2; thesis Figure 4), grounded:
    Root -> Get, Put (, Refuel);  Get -> Pickup, Navigate(R|G|Y|B);  Put -> Putdown,
    Navigate(R|G|Y|B);  Refuel -> Fillup, Navigate(F);  Navigate(t) -> north, south, east, west.
    Get ends when the passenger is in the taxi; Put when it is not (goal: at its destination);
    Refuel when the tank is full; Navigate(t) when the taxi is at t.
    State abstractions (``abstraction=True``), each safe in Dietterich's sense:
    Navigate(t): taxi cell (plus fuel in the fuel variant, since running dry ends it);
    Get: taxi cell, passenger; Put: taxi cell, destination; Refuel: taxi cell, fuel;
    Root: passenger, destination (full state in the fuel variant: whether to refuel depends on
    where the taxi is and how much fuel it has); moves: constant (fuel variant: tank empty?);
    pickup: legal?; putdown: deliver / drop-elsewhere / illegal; fillup: constant.
    ``abstraction=False`` gives every node the full state.

Choices where the sources are silent: the thesis's Figure 3 (where F is) is not in its text,
    so F defaults to the centre cell (2, 2); the tank holds ``fuel_capacity`` = 12 units, the top
    of the thesis's 5-12 starting range, and fillup fills it.

References: T. G. Dietterich, "Hierarchical Reinforcement Learning with the MAXQ Value Function
    Decomposition", JAIR 13:227-303, 2000, sections 3.1, 5 and 7.1; Gymnasium
    ``toy_text/taxi.py``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from maxq.encoding import MixedRadix
from maxq.exploration import EpsilonGreedy
from maxq.hierarchy import Abstraction, Hierarchy, MaxNode, ground
from maxq.mdp import TabularModel, TabularMDP
from maxq.schedules import (STOCHASTIC_LEARNING_RATE, Constant, ExponentialDecay, InverseDecay,
                            PerNode, Schedule)

MAP = (
    "+---------+",
    "|R: | : :G|",
    "| : | : : |",
    "| : : : : |",
    "| | : | : |",
    "|Y| : |B: |",
    "+---------+",
)
N_ROWS = N_COLS = 5
DEPOTS = ((0, 0), (0, 4), (4, 0), (4, 3))
DEPOT_NAMES = ("R", "G", "Y", "B")
IN_TAXI = 4
SOUTH, NORTH, EAST, WEST, PICKUP, PUTDOWN, FILLUP = range(7)
ACTION_NAMES = ("south", "north", "east", "west", "pickup", "putdown", "fillup")
MOVES = {SOUTH: (1, 0), NORTH: (-1, 0), EAST: (0, 1), WEST: (0, -1)}
# Perpendicular slips of a noisy move (Dietterich's stochastic taxi): (left, right) of heading.
SLIPS = {SOUTH: (EAST, WEST), NORTH: (WEST, EAST), EAST: (NORTH, SOUTH), WEST: (SOUTH, NORTH)}
STEP_REWARD = -1.0
DELIVERY_REWARD = 20.0
ILLEGAL_REWARD = -10.0
EMPTY_TANK_REWARD = -20.0
STOCHASTIC_MOVE_SUCCESS = 0.8  # Dietterich's stochastic Taxi
WRONG_PUTDOWN_RULES = ("illegal", "drop")


@dataclasses.dataclass(frozen=True)
class TaxiConfig:
    """Options of the Taxi domain.

    Attributes:
        fuel: the fuel variant (seven actions, fuel in the state).
        stochastic: noisy moves (Dietterich's stochastic Taxi): ``move_success_probability``
            becomes :data:`STOCHASTIC_MOVE_SUCCESS` unless given below 1; a config given a
            probability below 1 is stochastic too, so the two fields always agree.
        move_success_probability: probability a move goes where intended; the rest splits
            evenly between the two perpendicular moves (1.0 = deterministic).
        passenger_may_start_at_destination: include starts with source == destination.
        wrong_putdown: ``"illegal"`` (Dietterich: -10, nothing happens) or ``"drop"``
            (Gymnasium: at another depot the passenger gets out there, reward -1).
        fuel_capacity: units in a full tank (fuel variant).
        start_fuel_min: smallest starting fuel (fuel variant).
        start_fuel_max: largest starting fuel (fuel variant).
        fuel_station: (row, col) of F (fuel variant).
    """

    fuel: bool = False
    stochastic: bool = False
    move_success_probability: float = 1.0
    passenger_may_start_at_destination: bool = False
    wrong_putdown: str = "illegal"
    fuel_capacity: int = 12
    start_fuel_min: int = 5
    start_fuel_max: int = 12
    fuel_station: tuple[int, int] = (2, 2)

    def __post_init__(self):
        if not 0.0 < self.move_success_probability <= 1.0:
            raise ValueError(f"TaxiConfig.move_success_probability must be in (0, 1], got "
                             f"{self.move_success_probability}")
        if self.stochastic and self.move_success_probability == 1.0:
            object.__setattr__(self, "move_success_probability", STOCHASTIC_MOVE_SUCCESS)
        if self.move_success_probability < 1.0:
            object.__setattr__(self, "stochastic", True)
        if self.wrong_putdown not in WRONG_PUTDOWN_RULES:
            raise ValueError(f"TaxiConfig.wrong_putdown must be one of {WRONG_PUTDOWN_RULES}, "
                             f"got {self.wrong_putdown!r}")
        if self.fuel and not 0 <= self.start_fuel_min <= self.start_fuel_max <= self.fuel_capacity:
            raise ValueError("TaxiConfig: need 0 <= start_fuel_min <= start_fuel_max <= "
                             f"fuel_capacity, got {self.start_fuel_min}, {self.start_fuel_max}, "
                             f"{self.fuel_capacity}")
        r, c = self.fuel_station
        if not (0 <= r < N_ROWS and 0 <= c < N_COLS):
            raise ValueError(f"TaxiConfig.fuel_station must be a cell of the 5x5 grid, got {(r, c)}")


def encoding(config: TaxiConfig) -> MixedRadix:
    """The state encoding (rows, cols, passenger, destination[, fuel])."""
    if config.fuel:
        return MixedRadix((N_ROWS, N_COLS, 5, 4, config.fuel_capacity + 1),
                          ("row", "col", "passenger", "destination", "fuel"))
    return MixedRadix((N_ROWS, N_COLS, 5, 4), ("row", "col", "passenger", "destination"))


def n_actions(config: TaxiConfig) -> int:
    return 7 if config.fuel else 6


def _move(row: int, col: int, action: int) -> tuple[int, int]:
    """Gymnasium's move rule: N/S clamp at the border; E/W blocked by '|' in MAP."""
    if action == SOUTH:
        return min(row + 1, N_ROWS - 1), col
    if action == NORTH:
        return max(row - 1, 0), col
    if action == EAST:
        return (row, col + 1) if MAP[1 + row][2 * col + 2] == ":" else (row, col)
    return (row, col - 1) if MAP[1 + row][2 * col] == ":" else (row, col)


def _outcomes(config: TaxiConfig, row, col, passenger, dest, fuel, action):
    """[(probability, (row, col, passenger, fuel), reward, terminated)] of one action."""
    cap = config.fuel_capacity
    if action in MOVES:
        if config.fuel and fuel == 0:
            return [(1.0, (row, col, passenger, fuel), EMPTY_TANK_REWARD, True)]
        f2 = fuel - 1 if config.fuel else fuel
        p = config.move_success_probability
        moves = [(p, action)]
        if p < 1.0:
            left, right = SLIPS[action]
            moves += [((1 - p) / 2, left), ((1 - p) / 2, right)]
        return [(q, (*_move(row, col, m), passenger, f2), STEP_REWARD, False) for q, m in moves]
    here = (row, col)
    if action == PICKUP:
        if passenger < IN_TAXI and here == DEPOTS[passenger]:
            return [(1.0, (row, col, IN_TAXI, fuel), STEP_REWARD, False)]
        return [(1.0, (row, col, passenger, fuel), ILLEGAL_REWARD, False)]
    if action == PUTDOWN:
        if passenger == IN_TAXI and here == DEPOTS[dest]:
            return [(1.0, (row, col, dest, fuel), DELIVERY_REWARD, True)]
        if passenger == IN_TAXI and here in DEPOTS and config.wrong_putdown == "drop":
            return [(1.0, (row, col, DEPOTS.index(here), fuel), STEP_REWARD, False)]
        return [(1.0, (row, col, passenger, fuel), ILLEGAL_REWARD, False)]
    # FILLUP
    f2 = cap if here == tuple(config.fuel_station) else fuel
    return [(1.0, (row, col, passenger, f2), STEP_REWARD, False)]


def taxi_model(config: TaxiConfig = TaxiConfig()) -> TabularModel:
    """The full tabular model (every state and action) of the configured Taxi."""
    enc = encoding(config)
    fuels = range(config.fuel_capacity + 1) if config.fuel else (0,)
    outcomes: list = [None] * enc.size
    starts = []
    for row in range(N_ROWS):
        for col in range(N_COLS):
            for passenger in range(5):
                for dest in range(4):
                    for fuel in fuels:
                        key = (row, col, passenger, dest) + ((fuel,) if config.fuel else ())
                        s = enc.encode(*key)
                        acts = []
                        for a in range(n_actions(config)):
                            outs = []
                            for p, (r2, c2, p2, f2), rew, term in _outcomes(
                                    config, row, col, passenger, dest, fuel, a):
                                key2 = (r2, c2, p2, dest) + ((f2,) if config.fuel else ())
                                outs.append((p, enc.encode(*key2), rew, term))
                            acts.append(outs)
                        outcomes[s] = acts
                        start_ok = (passenger < IN_TAXI and (
                            passenger != dest or config.passenger_may_start_at_destination))
                        fuel_ok = (not config.fuel
                                   or config.start_fuel_min <= fuel <= config.start_fuel_max)
                        if start_ok and fuel_ok:
                            starts.append(s)
    return TabularModel.from_outcomes(outcomes, starts)


def taxi_mdp(config: TaxiConfig = TaxiConfig(), *, horizon: int | None = None) -> TabularMDP:
    """A runnable Taxi MDP (gamma = 1, undiscounted, as in Dietterich's experiments)."""
    return TabularMDP(taxi_model(config), 1.0, horizon=horizon,
                      action_names=ACTION_NAMES[:n_actions(config)])


def _putdown_class(r, c, p, d, f) -> int:
    """Putdown's abstract state: 0 at the destination with the passenger, 1 at another depot
    with the passenger, 2 otherwise (an illegal putdown)."""
    if p == IN_TAXI and (r, c) == DEPOTS[d]:
        return 0
    if p == IN_TAXI and (r, c) in DEPOTS:
        return 1
    return 2


def _primitive_nodes(table, *, fuel: bool, abstraction: bool, n: int) -> list[MaxNode]:
    """The four moves, pickup and putdown of :func:`taxi_hierarchy`, with their abstractions
    (``table(fn, size, name)`` makes one from a function of (row, col, passenger, destination,
    fuel); ``n`` is the number of states)."""
    move_ab = (table(lambda r, c, p, d, f: int(f == 0), 2, "tank_empty") if fuel
               else (Abstraction.constant() if abstraction else Abstraction.identity(n)))
    nodes = [MaxNode.primitive(name, action=a, abstraction=move_ab)
             for name, a in (("north", NORTH), ("south", SOUTH), ("east", EAST), ("west", WEST))]
    nodes.append(MaxNode.primitive("pickup", action=PICKUP, abstraction=table(
        lambda r, c, p, d, f: int(not (p < IN_TAXI and (r, c) == DEPOTS[p])), 2, "pickup_legal")))
    nodes.append(MaxNode.primitive("putdown", action=PUTDOWN,
                                   abstraction=table(_putdown_class, 3, "putdown_outcome")))
    return nodes


def taxi_hierarchy(config: TaxiConfig = TaxiConfig(), *, abstraction: bool = True,
                   put_non_goal_pseudo_reward: float = -100.0) -> Hierarchy:
    """Dietterich's MAXQ graph for the configured Taxi (see the module docstring).

    Args:
        config: the domain options (the fuel variant adds Refuel, Navigate(F) and fillup).
        abstraction: Dietterich-style state abstractions (True) or the full state everywhere.
        put_non_goal_pseudo_reward: R~ of Put at its non-goal terminals: the passenger out of
            the taxi somewhere other than the destination (``wrong_putdown="drop"``), or the
            tank running dry (fuel variant). Without it, Put's own policy would learn to drop
            the passenger at the nearest depot under Gymnasium's rule. MAXQ-0 ignores it.
    """
    enc = encoding(config)
    n = enc.size
    fuel = config.fuel

    def factors(*fn_args):
        return fn_args[0], fn_args[1], fn_args[2], fn_args[3], (fn_args[4] if fuel else 0)

    def table(fn, size, name):
        if not abstraction:
            return Abstraction.identity(n)
        return Abstraction.lookup(enc.lookup(lambda *d: fn(*factors(*d))), size, name)

    def mask(fn):
        return enc.mask(lambda *d: fn(*factors(*d)))

    cap1 = config.fuel_capacity + 1
    cell = lambda r, c: r * N_COLS + c  # noqa: E731
    targets = dict(zip(DEPOT_NAMES, DEPOTS))
    if fuel:
        targets["F"] = tuple(config.fuel_station)

    def navigate(name: str, t: str) -> MaxNode:
        tr, tc = targets[t]
        if fuel:
            ab = table(lambda r, c, p, d, f: cell(r, c) * cap1 + f, 25 * cap1, "taxi,fuel")
        else:
            ab = table(lambda r, c, p, d, f: cell(r, c), 25, "taxi")
        return MaxNode.composite(name, children=("north", "south", "east", "west"),
                                 terminated=mask(lambda r, c, p, d, f: (r, c) == (tr, tc)),
                                 abstraction=ab, parameter=t)

    nav_names = [f"Navigate({t})" for t in DEPOT_NAMES]
    nodes = [
        MaxNode.composite(
            "Root", children=("Get", "Put") + (("Refuel",) if fuel else ()),
            terminated=np.zeros(n, dtype=bool),  # ends only when the episode does
            abstraction=(Abstraction.identity(n) if fuel or not abstraction else
                         table(lambda r, c, p, d, f: p * 4 + d, 20, "passenger,destination"))),
        MaxNode.composite(
            "Get", children=("pickup", *nav_names),
            terminated=mask(lambda r, c, p, d, f: p == IN_TAXI),
            abstraction=table(lambda r, c, p, d, f: (cell(r, c) * 5 + p) * (cap1 if fuel else 1)
                              + (f if fuel else 0), 125 * (cap1 if fuel else 1),
                              "taxi,passenger" + (",fuel" if fuel else ""))),
        MaxNode.composite(
            "Put", children=("putdown", *nav_names),
            terminated=mask(lambda r, c, p, d, f: p != IN_TAXI),
            goal=mask(lambda r, c, p, d, f: p == d),
            non_goal_pseudo_reward=put_non_goal_pseudo_reward,
            abstraction=table(lambda r, c, p, d, f: (cell(r, c) * 4 + d) * (cap1 if fuel else 1)
                              + (f if fuel else 0), 100 * (cap1 if fuel else 1),
                              "taxi,destination" + (",fuel" if fuel else ""))),
        *ground("Navigate", DEPOT_NAMES, navigate),
    ]
    nodes += _primitive_nodes(table, fuel=fuel, abstraction=abstraction, n=n)
    if fuel:
        nodes.append(MaxNode.composite(
            "Refuel", children=("fillup", "Navigate(F)"),
            terminated=mask(lambda r, c, p, d, f: f == config.fuel_capacity),
            abstraction=table(lambda r, c, p, d, f: cell(r, c) * cap1 + f, 25 * cap1, "taxi,fuel")))
        nodes.append(navigate("Navigate(F)", "F"))
        nodes.append(MaxNode.primitive("fillup", action=FILLUP, abstraction=(
            Abstraction.constant() if abstraction else Abstraction.identity(n))))
    return Hierarchy(nodes, root="Root", n_actions=n_actions(config))


# ---- tuned learning settings (measured with scripts/taxi_benchmark.py; see maxq/README.md) ------
# Zero-initialised completion tables are pessimistic for Get/Put/Root (their completions include
# the +20 delivery), so those nodes, invoked about once per episode, must keep exploring longer
# than the Navigate nodes, which are invoked many times per episode.
NAVIGATE_EPSILON = ExponentialDecay(1.0, 0.99, 0.01)
TOP_EPSILON = ExponentialDecay(1.0, 0.995, 0.01)
FLAT_EPSILON = ExponentialDecay(1.0, 0.999, 0.01)  # per episode
LEARNING_RATE = 1.0  # deterministic domain: the last sample is exact
# Fuel variant: where a child ends (how much fuel is left) depends on its exploratory moves, so a
# parent's completion samples are noisy. Exploration goes to zero (GLIE, InverseDecay) so the
# samples become greedy ones, and the parents average their samples (alpha 0.5). In 2M-step
# trials this lifted MAXQ-Q's greedy mean return from 4.9 to 6.7 (optimum 6.97); flat Q gains
# from the same change (1.1 -> 4.3), so both use it.
FUEL_NAVIGATE_EPSILON = InverseDecay(1.0, 50)
FUEL_TOP_EPSILON = InverseDecay(1.0, 2000)
FUEL_TOP_LEARNING_RATE = 0.5
FUEL_FLAT_EPSILON = InverseDecay(1.0, 2000)  # per episode
FUEL_FLAT_LEARNING_RATE = 0.5
# Stochastic Taxi (and stochastic fuel Taxi): every node and flat Q learn with the library's
# per-visit rate, whose samples are averaged down to the expected values (Robbins-Monro);
# rate 1 (or any constant) keeps following the last noisy sample (maxq/README.md).
STOCHASTIC_RATE = STOCHASTIC_LEARNING_RATE


def _top_nodes(config: TaxiConfig) -> tuple[str, ...]:
    return ("Root", "Get", "Put") + (("Refuel",) if config.fuel else ())


def maxq_exploration(config: TaxiConfig = TaxiConfig()) -> EpsilonGreedy:
    """Per-node epsilon-greedy for the Taxi hierarchy (cooled per invocation of each node)."""
    nav, top = ((FUEL_NAVIGATE_EPSILON, FUEL_TOP_EPSILON) if config.fuel
                else (NAVIGATE_EPSILON, TOP_EPSILON))
    return EpsilonGreedy(PerNode(nav, {name: top for name in _top_nodes(config)}))


def maxq_learning_rate(config: TaxiConfig = TaxiConfig()) -> PerNode:
    """Per-node learning rates for the Taxi hierarchy."""
    if config.stochastic:
        return PerNode(STOCHASTIC_RATE)
    if not config.fuel:
        return PerNode(Constant(LEARNING_RATE))
    return PerNode(Constant(1.0), {name: Constant(FUEL_TOP_LEARNING_RATE)
                                   for name in _top_nodes(config)})


def flat_exploration(config: TaxiConfig = TaxiConfig()) -> EpsilonGreedy:
    """Epsilon-greedy for flat Q on Taxi (cooled per episode)."""
    return EpsilonGreedy(FUEL_FLAT_EPSILON if config.fuel else FLAT_EPSILON)


def flat_learning_rate(config: TaxiConfig = TaxiConfig()) -> "float | Schedule":
    """Flat Q's learning rate on the configured Taxi."""
    if config.stochastic:
        return STOCHASTIC_RATE
    return FUEL_FLAT_LEARNING_RATE if config.fuel else LEARNING_RATE
