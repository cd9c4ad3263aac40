"""Test helper: the small room world the replay and executive tests run in."""

from worlds.spec import parse_world_spec

ROOM = parse_world_spec("""name: replay_room
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 . .#
  #     #
  #. . x#
  #######
""")
