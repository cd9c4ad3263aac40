"""Which victim or decoy part a SceneGraph geometry name belongs to.

:mod:`worlds.sdf` names each victim and decoy model ``<kind>_r<row>_c<col>`` and its geometries
``<model>::<part>``; :func:`diagrams.static_geometry.AnchorStaticGeometry` may prefix the scoped
name with ``anchored::``. :func:`victim_part_of` reads such a name back; the victim sensor labels
the parts with it, and the anchoring keeps those parts out of its merged meshes. Reads and writes
nothing.
"""

from worlds.sdf import parse_object_name


def victim_part_of(name: str):
    """(kind, row, col, part) of a victim/decoy geometry name such as ``victim_r3_c4::head``
    (also with the anchoring prefix ``anchored::``), else None."""
    parts = [p for p in name.split("::") if p and p != "anchored"]
    if not parts:
        return None
    parsed = parse_object_name(parts[0])
    if parsed is None or parsed[0] not in ("victim", "decoy"):
        return None
    return (*parsed, parts[-1] if len(parts) > 1 else parts[0])
