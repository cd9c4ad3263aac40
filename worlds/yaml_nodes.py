"""YAML for user files without alias bombs: nodes with their file positions, aliases refused.

A YAML alias (``*name``) repeats an anchored node; nested aliases grow exponentially when a
loader expands them (a "billion laughs" document of a few hundred bytes fills any memory), and
Drake's ``yaml_load_typed`` expands them. No project file needs one, so :func:`compose_yaml`
refuses every alias (and every anchor ``&name``) at its line and column, before any loader sees
the text. The world-spec parser (:mod:`worlds.spec`) and the scenario checks
(:mod:`diagrams.scenario_check`) read user YAML through it::

    node = compose_yaml(text, "my_world.yaml")      # a yaml.Node, or None for an empty file
    data = construct_yaml(node)                      # plain Python data (safe types only)

Errors are :class:`fileio.UserError` naming ``file:line:column``. Reads only ``text``.
"""

from __future__ import annotations

import yaml

from fileio import UserError, where

ALIAS_MESSAGE = ("YAML anchors and aliases (&name, *name) are not accepted (they can expand "
                 "without bound); write the value out")


class _NoAliasLoader(yaml.SafeLoader):
    """PyYAML's safe loader, stopping at the first anchor or alias."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            raise _Alias(event.start_mark)
        return super().compose_node(parent, index)


class _Alias(Exception):
    def __init__(self, mark):
        super().__init__("alias")
        self.mark = mark


def mark_of(node_or_mark) -> tuple[int, int]:
    """The 1-based (line, column) of a node (its start) or a PyYAML mark."""
    mark = getattr(node_or_mark, "start_mark", node_or_mark)
    return mark.line + 1, mark.column + 1


def compose_yaml(text: str, source: str) -> yaml.Node | None:
    """The YAML node tree of ``text`` (one document; None when empty). Raises UserError at
    ``source:line:column`` for invalid YAML or any anchor or alias."""
    loader = _NoAliasLoader(text)
    try:
        return loader.get_single_node()
    except _Alias as e:
        raise UserError(where(source, *mark_of(e.mark)), ALIAS_MESSAGE) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        problem = getattr(e, "problem", None) or str(e)
        raise UserError(where(source, *(mark_of(mark) if mark else (None, None))),
                        f"invalid YAML: {problem}") from None
    finally:
        loader.dispose()


def construct_yaml(node: yaml.Node | None):
    """The Python data of a node of :func:`compose_yaml` (safe types only; None for None)."""
    if node is None:
        return None
    loader = yaml.SafeLoader("")
    try:
        return loader.construct_document(node)
    finally:
        loader.dispose()


__all__ = ["ALIAS_MESSAGE", "compose_yaml", "construct_yaml", "mark_of"]
