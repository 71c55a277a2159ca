"""Binding enumeration: the bindings of a method's free variables that its staged
preconditions and the IA table allow, in declaration order, and the subtask instances a chosen
binding makes."""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from planner.compiled import CompiledCondition, CompiledDomain, CompiledIAUse, CompiledMethod, CompiledTerm
from planner.problem import StateSchema, StateView
from planner.search.explain import Attempt
from planner.search.nodes import Node
from planner.search.symmetry import Symmetry

if TYPE_CHECKING:
    from planner.ia import IATable
    from planner.search import SearchStats

# A subtask instance a method makes, as a tuple ``(task, args, preds)``: the action or task
# name, its arguments and the ids of the instances it waits for.
Instance = tuple[str, tuple[Any, ...], list[int]]


class Binder:
    """Chooses the values of methods' free variables and instantiates their subtasks.

    Args:
        domain: The compiled domain.
        schema: The problem's state schema.
        ia: The IA table, or ``None`` (no IA checks).
        symmetry: Symmetry pruning, or ``None``.
    """

    def __init__(self, domain: CompiledDomain, schema: StateSchema, ia: IATable | None, symmetry: Symmetry | None) -> None:
        self.schema = schema
        self.ia = ia
        self.symmetry = symmetry
        self._ia_cache: dict[tuple[Any, ...], str | None] | None = (
            {} if ia is not None and _ia_depends_on_static_facts(ia, domain) else None
        )

    def bindings(
        self,
        node: Node,
        method: CompiledMethod,
        binding: dict[str, Any],
        view: StateView,
        attempts: list[Attempt] | None,
        stats: SearchStats,
    ) -> Iterator[dict[str, Any]]:
        """Yield every binding of the method's variables that passes its preconditions and the
        IA table, in declaration order, skipping bindings symmetric to an earlier one.

        Args:
            node: The node being expanded.
            method: The method.
            binding: The task's parameter values.
            view: The node's state.
            attempts: Where to note the bindings that fail and why (``None``: not noted).
            stats: Search statistics (symmetric bindings skipped are counted).

        Yields:
            The full bindings (parameters and variables).
        """
        failed = _failed_condition(method.stage_conditions[0], view, binding)
        if failed:
            if attempts is not None:
                attempts.append((method.name, dict(binding), failed, ()))
            return
        reasons = self.ia_reasons(method.stage_ia[0], binding, view)
        if reasons:
            if attempts is not None:
                attempts.append((method.name, dict(binding), None, tuple(reasons)))
            return
        if not method.variables:
            yield dict(binding)
            return
        yield from self._bind_from(node, method, dict(binding), view, 0, attempts, stats)

    def _bind_from(
        self,
        node: Node,
        method: CompiledMethod,
        binding: dict[str, Any],
        view: StateView,
        index: int,
        attempts: list[Attempt] | None,
        stats: SearchStats,
    ) -> Iterator[dict[str, Any]]:
        name, domain_spec = method.variables[index]
        candidates = self._candidates(domain_spec, view, binding)
        last = index == len(method.variables) - 1
        conditions = method.stage_conditions[index + 1]
        ia_uses = method.stage_ia[index + 1]
        symmetry = self.symmetry
        units = symmetry.unit_of if symmetry is not None else {}
        for candidate in candidates:
            if candidate in units:
                binding.pop(name, None)
                if symmetry.is_redundant(node, candidate, candidates, binding):
                    stats.symmetric_skipped += 1
                    continue
            binding[name] = candidate
            reasons = self.ia_reasons(ia_uses, binding, view)
            if reasons:
                if attempts is not None:
                    attempts.append((method.name, dict(binding), None, tuple(reasons)))
                continue
            failed = _failed_condition(conditions, view, binding)
            if failed:
                if attempts is not None:
                    attempts.append((method.name, dict(binding), failed, ()))
                continue
            if last:
                yield dict(binding)
            else:
                yield from self._bind_from(node, method, binding, view, index + 1, attempts, stats)
        binding.pop(name, None)

    def _candidates(self, domain_spec: str | CompiledTerm, view: StateView, binding: dict[str, Any]) -> tuple[Any, ...]:
        if isinstance(domain_spec, str):
            return self.schema.by_type[domain_spec]
        collection = domain_spec.evaluate(view, binding)
        return self._ordered_members(collection, domain_spec.value_type)

    def _ordered_members(self, collection: Any, member_type: str) -> tuple[Any, ...]:
        if member_type in self.schema.by_type:
            return tuple(entity for entity in self.schema.by_type[member_type] if entity in collection)
        return tuple(sorted(collection, key=lambda value: (str(type(value)), str(value))))

    def instances(self, method: CompiledMethod, binding: dict[str, Any], view: StateView, next_id: int) -> list[Instance]:
        """The subtask instances of a method under a full binding, in canonical order.

        Args:
            method: The method.
            binding: Its parameters' and variables' values.
            view: The state it is applied in.
            next_id: The id the first instance gets (the others follow in order).

        Returns:
            One instance per subtask, and per member for a ``ForEach``.
        """
        instances: list[Instance] = []
        resolved: dict[int, list[int]] = {}
        for template in method.subtasks:
            preds: list[int] = []
            for pred in template.after:
                preds.extend(resolved[pred])
            if template.foreach is None:
                args = tuple(term.evaluate(view, binding) for term in template.args)
                instances.append((template.task, args, preds))
                resolved[template.id] = [next_id + len(instances) - 1]
                continue
            var, over, where, sequential = template.foreach
            if isinstance(over, str):
                members = self.schema.by_type[over]
            else:
                members = self._ordered_members(over.evaluate(view, binding), over.value_type)
            made: list[int] = []
            inner = dict(binding)
            for member in members:
                inner[var] = member
                if any(not condition.holds(view, inner) for condition in where):
                    continue
                args = tuple(term.evaluate(view, inner) for term in template.args)
                member_preds = list(preds)
                if sequential and made:
                    member_preds.append(made[-1])
                instances.append((template.task, args, member_preds))
                made.append(next_id + len(instances) - 1)
            resolved[template.id] = (made[-1:] if sequential else made) if made else list(preds)
        return instances

    def ia_reasons(self, uses: list[CompiledIAUse], binding: dict[str, Any], view: StateView) -> list[str]:
        """Why the IA table rules out the agents a binding gives some IA uses.

        Args:
            uses: The IA uses to check.
            binding: The values bound.
            view: The state.

        Returns:
            One reason per use the table rules out (empty: all allowed, or no table).
        """
        if self.ia is None or not uses:
            return []
        reasons = []
        for use in uses:
            reason = self.ia_reason(use, binding, view)
            if reason is not None:
                reasons.append(reason)
        return reasons

    def ia_reason(self, use: CompiledIAUse, binding: dict[str, Any], view: StateView) -> str | None:
        """Why the IA table rules out the performer or a supporter of one IA use.

        Args:
            use: The IA use.
            binding: The values bound.
            view: The state.

        Returns:
            The reason, or ``None`` when the table allows them.
        """
        performer = use.performer.evaluate(view, binding)
        supporters = tuple(supporter.evaluate(view, binding) for supporter in use.supporters)
        cache = self._ia_cache
        key = (use.subtask, performer, supporters)
        if cache is not None and key in cache:
            return cache[key]
        reason = self.ia.may_perform(use.subtask, performer, view, supported=bool(supporters))
        if reason is None:
            for supporter in supporters:
                reason = self.ia.may_support(use.subtask, supporter, view)
                if reason is not None:
                    break
        if cache is not None:
            cache[key] = reason
        return reason


def _ia_depends_on_static_facts(ia: IATable, domain: CompiledDomain) -> bool:
    """Whether the table's answers depend on static facts only (so they can be cached)."""
    attribute = ia.member_attribute
    if attribute is None:
        return True
    for entity_type in domain.types.values():
        spec = entity_type.attributes.get(attribute)
        if entity_type.is_agent and spec is not None and not spec.static:
            return False
    return True


def _failed_condition(conditions: list[CompiledCondition], view: StateView, binding: dict[str, Any]) -> CompiledCondition | None:
    for condition in conditions:
        if not condition.holds(view, binding):
            return condition
    return None
