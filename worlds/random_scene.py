"""Random rescue scenes in the world-spec format: rooms with doors, rubble, furniture, holes, ramps,
victims and decoys, every cell explorable.

:func:`random_world_spec` draws a rectangular W x H cell plan from a seeded numpy Generator:

1. Rooms: the plan is split recursively (binary space partition) along a random line until every
   room side is at most ``room_size + 1`` cells (no side below 2 cells, so doors have a cell on
   each side). Each split wall gets one door (so the rooms form a connected tree) and every
   other edge of it is a further door with probability ``extra_doors``. Posts stand wherever a
   wall edge meets them.
2. Robot starts 1..``n_robots`` on distinct random cells.
3. Ramps (``ramps`` of them) on cells with a walled side whose opposite neighbour is kept open,
   so the ramp descends into the wall (:func:`worlds.sdf.ramp_heading`).
4. Victims and decoys (exact counts), then holes, large rubble, chairs and desks (densities:
   fractions of the cells, rounded), then small rubble. A blocking object goes on a random cell
   only if the plan stays explorable (:mod:`worlds.reachability`: every drivable cell and ramp
   reached from robot 1's start, every other cell next to a reached drivable cell); a density
   cell that fits nowhere is dropped, a victim or decoy that fits nowhere is an error.

The result is a :class:`~worlds.spec.WorldSpec` (``spec.save(path)`` writes it with
``WorldSpec.to_yaml()``). A 9 x 9 scene takes about a millisecond.

Usage as a script (writes the spec and prints its plan):
    python -m worlds.random_scene --seed 3 [--width 9 --height 9 --robots 2] [--out scene.yaml]
"""

from __future__ import annotations

import argparse
import sys
import numpy as np

from worlds.spec import MAX_ROBOTS, MAX_SIDE, NAME_PATTERN, WorldSpec, make_world_spec

MIN_SIDE = 2  # cells; the smallest plan and room side
MAX_BLOCKING_FRACTION = 0.6  # the densities of blocking kinds may add up to at most this

# Traversal classes of the cell characters (worlds.reachability's rules, on characters).
_PASS = frozenset(".rX")  # 'X' marks a robot start while generating
_BLOCKING = frozenset("Rcdhvx")


class _Plan:
    """A plan under construction: cell characters and wall flags of the edges."""

    def __init__(self, height: int, width: int):
        self.H, self.W = height, width
        self.cells = ["."] * (height * width)  # flat, index r * W + c
        # vwall[r][j]: wall on the edge between columns j - 1 and j of row r (j = 0 .. W).
        self.vwall = [[c in (0, width) for c in range(width + 1)] for _ in range(height)]
        # hwall[i][c]: wall on the edge between rows i - 1 and i of column c (i = 0 .. H).
        self.hwall = [[r in (0, height)] * width for r in range(height + 1)]

    def open_neighbours(self, r: int, c: int):
        if not self.vwall[r][c + 1]:
            yield r, c + 1
        if not self.hwall[r][c]:
            yield r - 1, c
        if not self.vwall[r][c]:
            yield r, c - 1
        if not self.hwall[r + 1][c]:
            yield r + 1, c

    def walled_sides(self, r: int, c: int) -> list[tuple[int, tuple[int, int]]]:
        """(heading, opposite neighbour) for each walled side, headings E, N, W, S."""
        out = []
        for heading, walled, back in ((0, self.vwall[r][c + 1], (r, c - 1)),
                                      (1, self.hwall[r][c], (r + 1, c)),
                                      (2, self.vwall[r][c], (r, c + 1)),
                                      (3, self.hwall[r + 1][c], (r - 1, c))):
            if walled:
                out.append((heading, back))
        return out

    def back_is_open(self, r: int, c: int, heading: int) -> bool:
        return {0: not self.vwall[r][c], 1: not self.hwall[r + 1][c],
                2: not self.vwall[r][c + 1], 3: not self.hwall[r][c]}[heading]

    def freeze_walls(self) -> None:
        """Caches the open-edge adjacency (flat indices) once the walls are final."""
        W = self.W
        self.adjacency = [[r2 * W + c2 for r2, c2 in self.open_neighbours(r, c)]
                          for r in range(self.H) for c in range(W)]

    def explorable(self, start: int) -> bool:
        """The reachability rules of :mod:`worlds.reachability`, on flat arrays (fast)."""
        cells, adjacency, n = self.cells, self.adjacency, self.H * self.W
        seen = bytearray(n)
        observed = bytearray(n)
        seen[start] = 1
        stack = [start]
        while stack:
            i = stack.pop()
            if cells[i] not in _PASS:
                continue  # a ramp: reached, not passed through
            observed[i] = 1
            for j in adjacency[i]:
                observed[j] = 1
                if not seen[j] and cells[j] not in _BLOCKING:
                    seen[j] = 1
                    stack.append(j)
        return all(observed) and all(seen[i] for i in range(n) if cells[i] not in _BLOCKING)

    def rows(self, starts: list[tuple[int, int]]) -> list[str]:
        H, W = self.H, self.W
        cells = [self.cells[r * W:(r + 1) * W] for r in range(H)]
        for k, (r, c) in enumerate(starts):
            cells[r][c] = str(k + 1)
        out = []
        for pr in range(2 * H + 1):
            line = []
            for pc in range(2 * W + 1):
                r, c = (pr - 1) // 2, (pc - 1) // 2
                if pr % 2 and pc % 2:
                    line.append(cells[r][c])
                elif pr % 2:  # vertical edge east of (r, c)
                    line.append("#" if self.vwall[r][pc // 2] else " ")
                elif pc % 2:  # horizontal edge north of row pr // 2
                    line.append("#" if self.hwall[pr // 2][c] else " ")
                else:
                    line.append("#" if self._post(pr // 2, pc // 2) else " ")
            out.append("".join(line))
        return out

    def _post(self, i: int, j: int) -> bool:
        """A post at the corner between rows i-1, i and columns j-1, j."""
        return ((i > 0 and self.vwall[i - 1][j]) or (i < self.H and self.vwall[i][j])
                or (j > 0 and self.hwall[i][j - 1]) or (j < self.W and self.hwall[i][j]))


def _split_rooms(plan: _Plan, rng: np.random.Generator, r0: int, r1: int, c0: int, c1: int,
                 room_size: int, extra_doors: float) -> None:
    """Recursive binary space partition of rows [r0, r1) x columns [c0, c1)."""
    h, w = r1 - r0, c1 - c0
    limit = room_size + 1
    can_rows, can_cols = h >= 2 * MIN_SIDE and h > limit, w >= 2 * MIN_SIDE and w > limit
    if not (can_rows or can_cols):
        return
    split_rows = can_rows and (not can_cols or h > w or (h == w and rng.random() < 0.5))
    if split_rows:
        at = int(rng.integers(r0 + MIN_SIDE, r1 - MIN_SIDE + 1))
        door = int(rng.integers(c0, c1))
        for c in range(c0, c1):
            plan.hwall[at][c] = c != door and rng.random() >= extra_doors
        _split_rooms(plan, rng, r0, at, c0, c1, room_size, extra_doors)
        _split_rooms(plan, rng, at, r1, c0, c1, room_size, extra_doors)
    else:
        at = int(rng.integers(c0 + MIN_SIDE, c1 - MIN_SIDE + 1))
        door = int(rng.integers(r0, r1))
        for r in range(r0, r1):
            plan.vwall[r][at] = r != door and rng.random() >= extra_doors
        _split_rooms(plan, rng, r0, r1, c0, at, room_size, extra_doors)
        _split_rooms(plan, rng, r0, r1, at, c1, room_size, extra_doors)


def _check_int(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


def _check_fraction(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
        raise ValueError(f"{name} must be a number in [0, 1], got {value!r}")
    return float(value)


def random_world_spec(
    seed: int,
    *,
    width: int = 9,
    height: int = 9,
    n_robots: int = 1,
    room_size: int = 3,
    extra_doors: float = 0.15,
    victims: int = 2,
    decoys: int = 1,
    ramps: int = 1,
    holes: float = 0.03,
    large_rubble: float = 0.04,
    chairs: float = 0.03,
    desks: float = 0.03,
    small_rubble: float = 0.08,
    cell_size: float = 0.6,
    wall_height: float = 1.0,
    name: str | None = None,
) -> WorldSpec:
    """A random explorable scene (deterministic for a given seed and options).

    Args:
        seed: seed of the numpy Generator (a non-negative integer).
        width, height: plan size W x H (in cells, 2..64 each).
        n_robots: number of robot starts (1..9, at most a third of the cells).
        room_size: rooms are split until no side exceeds ``room_size + 1`` cells (>= 2; a value
            >= max(width, height) gives one open hall).
        extra_doors: probability that an edge of a room wall other than its door is also open.
        victims, decoys, ramps: exact numbers of victim, decoy and ramp cells.
        holes, large_rubble, chairs, desks, small_rubble: fractions of the cells (rounded) of each
            kind; the blocking ones (all but small rubble) add up to at most 0.6.
        cell_size, wall_height: as in a spec file (in metres).
        name: the spec's name (default ``random_<seed>``).
    """
    seed = _check_int("seed", seed, 0, 2**63 - 1)
    W = _check_int("width", width, MIN_SIDE, MAX_SIDE)
    H = _check_int("height", height, MIN_SIDE, MAX_SIDE)
    n = W * H
    n_robots = _check_int("n_robots", n_robots, 1, min(MAX_ROBOTS, max(1, n // 3)))
    room_size = _check_int("room_size", room_size, MIN_SIDE, MAX_SIDE)
    extra_doors = _check_fraction("extra_doors", extra_doors)
    contents = _checked_contents(n, victims=victims, decoys=decoys, ramps=ramps, holes=holes,
                                 large_rubble=large_rubble, chairs=chairs, desks=desks,
                                 small_rubble=small_rubble)
    if name is None:
        name = f"random_{seed}"
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise ValueError(f"name must be a letter followed by letters, digits, '_' or '-', "
                         f"got {name!r}")

    rng = np.random.default_rng(seed)
    plan = _Plan(H, W)
    _split_rooms(plan, rng, 0, H, 0, W, room_size, extra_doors)
    plan.freeze_walls()
    order = [(int(k) // W, int(k) % W) for k in rng.permutation(n)]
    starts = order[:n_robots]
    for r, c in starts:
        plan.cells[r * W + c] = "X"
    _Scatter(plan, rng, order[n_robots:], starts[0]).fill(*contents)
    for r, c in starts:
        plan.cells[r * W + c] = "."
    return make_world_spec(plan.rows(starts), name=name, cell_size=cell_size,
                           wall_height=wall_height, source=f"<random_world_spec seed={seed}>")


def _checked_contents(n: int, *, victims, decoys, ramps, holes, large_rubble, chairs, desks,
                      small_rubble) -> tuple[dict, dict, float]:
    """The checked contents of a scene of ``n`` cells: (exact counts of the ``v``, ``x``, ``s``
    cells, densities of the blocking kinds ``h``, ``R``, ``c``, ``d``, density of small rubble);
    raises ValueError naming the first bad argument or a blocking total over the limit."""
    counts = {"v": _check_int("victims", victims, 0, n), "x": _check_int("decoys", decoys, 0, n),
              "s": _check_int("ramps", ramps, 0, n)}
    densities = {"h": _check_fraction("holes", holes),
                 "R": _check_fraction("large_rubble", large_rubble),
                 "c": _check_fraction("chairs", chairs), "d": _check_fraction("desks", desks)}
    small = _check_fraction("small_rubble", small_rubble)
    blocking = sum(densities.values()) + (counts["v"] + counts["x"]) / n
    if blocking > MAX_BLOCKING_FRACTION:
        raise ValueError(f"holes + large_rubble + chairs + desks + (victims + decoys) / cells = "
                         f"{blocking:.2f} exceeds {MAX_BLOCKING_FRACTION}; lower them")
    return counts, densities, small


class _Scatter:
    """Places the objects of a scene on the free cells of a :class:`_Plan`, in a random order
    drawn from ``rng``, keeping every cell explorable from the start cell ``start`` (row, col)."""

    def __init__(self, plan: _Plan, rng, free: list, start: tuple[int, int]):
        self.plan, self.rng, self.free = plan, rng, free
        self.start = start[0] * plan.W + start[1]
        self.keep_open: set[tuple[int, int]] = set()  # the upper neighbours of ramps

    def fill(self, counts: dict, densities: dict, small: float) -> None:
        """Ramps, victims and decoys (exact counts), the blocking kinds, then small rubble."""
        n = self.plan.H * self.plan.W
        self.place("s", counts["s"], True, "ramps")
        self.place("v", counts["v"], True, "victims")
        self.place("x", counts["x"], True, "decoys")
        for char, density in densities.items():
            self.place(char, int(round(density * n)), False, char)
        self.place("r", int(round(small * n)), False, "small rubble")

    def place(self, char: str, wanted: int, required: bool, label: str) -> None:
        """Puts ``char`` on up to ``wanted`` free cells (ValueError if ``required`` and fewer
        fit), then reshuffles the free cells for the next kind."""
        plan, W = self.plan, self.plan.W
        placed = 0
        for r, c in self.free:
            if placed == wanted:
                break
            if plan.cells[r * W + c] != "." or (r, c) in self.keep_open:
                continue
            top = None
            if char == "s":
                # The side worlds.sdf.ramp_heading picks: the first walled one whose opposite
                # side is open; the ramp is entered from that opposite cell, kept drivable.
                sides = [b for h, b in plan.walled_sides(r, c) if plan.back_is_open(r, c, h)]
                if not sides or plan.cells[sides[0][0] * W + sides[0][1]] not in _PASS:
                    continue
                top = sides[0]
            plan.cells[r * W + c] = char
            if char in _BLOCKING or char == "s":
                if not plan.explorable(self.start):
                    plan.cells[r * W + c] = "."
                    continue
            if top is not None:
                self.keep_open.add(top)
            placed += 1
        if required and placed < wanted:
            raise ValueError(f"could not place {wanted} {label} in a {W} x {plan.H} scene "
                             f"(placed {placed}) without cutting cells off; lower the counts or "
                             f"densities")
        self.rng.shuffle(self.free)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Writes a random world spec.")
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--width", type=int, default=9)
    parser.add_argument("--height", type=int, default=9)
    parser.add_argument("--robots", type=int, default=1)
    parser.add_argument("--out", help="spec file to write (default: print only)")
    args = parser.parse_args(argv)
    try:
        spec = random_world_spec(args.seed, width=args.width, height=args.height,
                                 n_robots=args.robots)
    except ValueError as e:
        parser.error(str(e))
    print("\n".join(spec.plan))
    if args.out:
        spec.save(args.out)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
