"""Symmetry pruning: swaps of the units a problem declares interchangeable
(``Problem.declare_interchangeable``), checked against search nodes so that a binding is
explored once while swapping the units provably leaves the search state unchanged."""

from __future__ import annotations

from typing import Any

from planner.problem import Key, Problem, StateSchema
from planner.search.nodes import Node

_MISSING = object()


class Symmetry:
    """Swaps of declared interchangeable units, checked against search nodes.

    Args:
        problem: The problem (its ``interchangeable`` groups of units).
        schema: The problem's state schema.
    """

    def __init__(self, problem: Problem, schema: StateSchema) -> None:
        self.schema = schema
        self.unit_of: dict[str, list[tuple[int, int]]] = {}
        self.groups = problem.interchangeable
        self.swaps: dict[tuple[int, int, int], dict[str, str]] = {}
        for group_index, units in enumerate(self.groups):
            for unit_index, unit in enumerate(units):
                for entity in unit:
                    self.unit_of.setdefault(entity, []).append((group_index, unit_index))
            for i in range(len(units)):
                for j in range(i + 1, len(units)):
                    mapping = {}
                    for a, b in zip(units[i], units[j]):
                        mapping[a] = b
                        mapping[b] = a
                    if self._static_symmetric(mapping):
                        self.swaps[(group_index, i, j)] = mapping
        self.entity_keys: dict[str, tuple[str, ...]] = {
            entity: tuple(
                attribute for attribute, spec in schema.domain.types[type_name].attributes.items() if not spec.static
            )
            for entity, type_name in schema.entity_types.items()
        }
        unit_types = {schema.entity_types[e] for units in self.groups for unit in units for e in unit}
        # Dynamic facts whose value may name a swapped entity (they must be fixed by a swap).
        self.reference_keys: tuple[Key, ...] = tuple(
            (entity, attribute)
            for entity, type_name in schema.entity_types.items()
            for attribute, spec in schema.domain.types[type_name].attributes.items()
            if not spec.static and (spec.value_type in unit_types or spec.value_type == "any")
        )

    @staticmethod
    def _map(value: Any, mapping: dict[str, str]) -> Any:
        """Apply a swap to a value (entity names inside sets and tuples too)."""
        if isinstance(value, str):
            return mapping.get(value, value)
        if isinstance(value, frozenset):
            return frozenset(Symmetry._map(v, mapping) for v in value)
        if isinstance(value, tuple):
            return tuple(Symmetry._map(v, mapping) for v in value)
        return value

    def _static_symmetric(self, mapping: dict[str, str]) -> bool:
        static = self.schema.static
        for (entity, attribute), value in static.items():
            image = (mapping.get(entity, entity), attribute)
            if static.get(image, _MISSING) != self._map(value, mapping):
                return False
        return True

    def is_redundant(self, node: Node, candidate: Any, candidates: tuple[Any, ...], binding: dict[str, Any]) -> bool:
        """Whether ``candidate`` can be skipped: an earlier candidate is its image under a swap
        that maps the node (and every value bound so far) onto itself.

        Args:
            node: The node being expanded.
            candidate: The value about to be bound.
            candidates: Every value of the variable, in binding order.
            binding: The values bound so far (without the variable).

        Returns:
            ``True`` when binding ``candidate`` repeats an earlier candidate's subtree.
        """
        units = self.unit_of.get(candidate) if isinstance(candidate, str) else None
        if not units:
            return False
        position = candidates.index(candidate)
        for group_index, unit_index in units:
            for other in range(unit_index):
                mapping = self.swaps.get((group_index, other, unit_index))
                if mapping is None:
                    continue
                image = mapping[candidate]
                if image == candidate or image not in candidates or candidates.index(image) > position:
                    continue
                if any(self._map(value, mapping) != value for value in binding.values()):
                    continue
                if self._node_symmetric(node, (group_index, other, unit_index), mapping):
                    return True
        return False

    def _node_symmetric(self, node: Node, swap: tuple[int, int, int], mapping: dict[str, str]) -> bool:
        if node.cache is None:
            node.cache = {}
        cached = node.cache.get(swap)
        if cached is not None:
            return cached
        result = self._check(node, mapping)
        node.cache[swap] = result
        return result

    def _check(self, node: Node, mapping: dict[str, str]) -> bool:
        for pending in node.agenda:
            for arg in pending.args:
                if arg in mapping:
                    return False
        tracks = node.tracks
        acted = False
        for agent in mapping:
            if agent in tracks:
                a, b = tracks[agent], tracks[mapping[agent]]
                if a[0] != b[0] or a[1] != b[1] or tuple(x.name for x in a[2]) != tuple(x.name for x in b[2]):
                    return False
                acted = acted or a[1] > 0
        dynamic = node.dynamic
        times = node.times
        map_value = self._map
        for entity, image in mapping.items():
            for attribute in self.entity_keys.get(entity, ()):
                if dynamic.get((image, attribute), _MISSING) != map_value(dynamic.get((entity, attribute), _MISSING), mapping):
                    return False
                ta, tb = times.get((entity, attribute)), times.get((image, attribute))
                if (ta is None) != (tb is None):
                    return False
                if ta is not None and (ta[1] != tb[1] or ta[2] != tb[2] or map_value(ta[3], mapping) != tb[3]):
                    return False
        for key in self.reference_keys:
            if key[0] not in mapping and map_value(dynamic.get(key, _MISSING), mapping) != dynamic.get(key, _MISSING):
                return False
        if acted:
            # Facts of other entities last written by a swapped agent would link differently.
            for (entity, attribute), record in times.items():
                if entity not in mapping and map_value(record[3], mapping) != record[3]:
                    return False
        return True
