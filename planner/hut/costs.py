"""Costs and durations of the HUT actions, read off the planning state.

* Flights: fuel (distance x the kind's burn) plus the aircraft's risk weight times the leg's
  threat exposure in the current SAM states; duration = distance / the aircraft's speed.
* Work on station: dwell cost (risk weight x Ts at the place x seconds x ``dwell``) plus the
  expected cost of failing (``failure_penalty`` x (1 - success probability)), the success
  probability coming from the IA table's capacities under the place's threat; durations from
  the world's :class:`~planner.hut.world.ActionTimes`.
* Weapons: ``missile`` per missile fired.

Costs read the SAM states, so a flight past a SAM that an earlier attack destroys waits for
(and links to) that attack.
"""

from __future__ import annotations

from collections.abc import Sequence

from planner.hut.world import ActionTimes, HUTCosts, HUTTables


def tables(view) -> HUTTables:
    """The world's tables (a static attribute of the ``Mission`` entity)."""
    return view.get("Mission", "tables")


def costs(view) -> HUTCosts:
    """The world's cost constants."""
    return view.get("Mission", "costs")


def times(view) -> ActionTimes:
    """The world's durations of the actions on station."""
    return view.get("Mission", "times")


def removed_share(view, place: str) -> float:
    """How much of ``place``'s SAM threat is gone: 1 once destroyed, 0 while it stands."""
    return 0.0 if view.get(place, "defended") else 1.0


def leg_exposure(view, origin: str, dest: str) -> float:
    """Exposure of a leg in the current SAM states (only SAMs the leg passes near are read, so
    only those create causal links)."""
    table = tables(view)
    key = (origin, dest)
    value = table.exposure[key]
    for place, share in table.sam_share[key].items():
        if share > 1e-9:
            value -= removed_share(view, place) * share
    return max(value, table.exposure_floor[key])


def site_threat(view, place: str) -> float:
    """Ts at ``place`` in the current SAM states."""
    table = tables(view)
    value = table.site_threat[place]
    for defended, share in table.site_sam_share[place].items():
        if share > 1e-9:
            value -= removed_share(view, defended) * share
    return max(value, table.site_floor[place])


def fuel_needed(view, aircraft: str, origin: str, dest: str) -> float:
    """Fuel units of a leg (km x the kind's burn)."""
    return tables(view).distance[(origin, dest)] / 1000.0 * view.get(aircraft, "fuel_per_km")


def fly_cost(view, binding) -> float:
    aircraft, dest = binding["a"], binding["dest"]
    origin = view.get(aircraft, "position")
    return (
        costs(view).fuel * fuel_needed(view, aircraft, origin, dest)
        + view.get(aircraft, "risk_weight") * leg_exposure(view, origin, dest)
    )


def fly_duration(view, binding) -> float:
    aircraft, dest = binding["a"], binding["dest"]
    origin = view.get(aircraft, "position")
    return tables(view).distance[(origin, dest)] / view.get(aircraft, "speed")


def failure_cost(view, subtask: str, performer: str, supporters: Sequence[str], place: str) -> float:
    table = view.ia_table
    if table is None:
        return 0.0
    probability = table.success_probability(subtask, performer, supporters, view, site_threat(view, place))
    return costs(view).failure_penalty * (1.0 - probability)


def dwell_cost(view, aircraft: str, place: str, duration: float, factor: float = 1.0) -> float:
    return view.get(aircraft, "risk_weight") * site_threat(view, place) * duration * factor * costs(view).dwell


def search_duration(view, binding) -> float:
    return times(view).search


def search_cost(view, binding) -> float:
    scout, place = binding["a"], binding["tl"]
    return dwell_cost(view, scout, place, times(view).search) + failure_cost(view, "search", scout, (), place)


def escorted_search_cost(view, binding) -> float:
    scout, escort, place = binding["scout"], binding["escort"], binding["tl"]
    duration = times(view).search
    factor = costs(view).escort_factor
    return (
        dwell_cost(view, scout, place, duration, factor)
        + dwell_cost(view, escort, place, duration, factor)
        + failure_cost(view, "search", scout, (escort,), place)
    )


def target_place(view, binding) -> str:
    return view.get(binding["t"], "location")


def identify_duration(view, binding) -> float:
    return times(view).identify


def identify_cost(view, binding) -> float:
    place = target_place(view, binding)
    return dwell_cost(view, binding["a"], place, times(view).identify) + failure_cost(view, "identify", binding["a"], (), place)


def confirmed_identify_cost(view, binding) -> float:
    place = target_place(view, binding)
    return dwell_cost(view, binding["a"], place, times(view).identify) + failure_cost(
        view, "identify", binding["a"], (binding["s"],), place
    )


def suppress_duration(view, binding) -> float:
    return times(view).suppress


def suppress_cost(view, binding) -> float:
    place = binding["tl"]
    return (
        costs(view).missile
        + dwell_cost(view, binding["j"], place, times(view).suppress)
        + failure_cost(view, "suppress", binding["j"], (), place)
    )


def strike_duration(view, binding) -> float:
    return times(view).strike


def strike_cost(view, binding) -> float:
    place = target_place(view, binding)
    missiles = view.get(binding["t"], "missiles_needed")
    return (
        costs(view).missile * missiles
        + dwell_cost(view, binding["a"], place, times(view).strike)
        + failure_cost(view, "strike", binding["a"], (), place)
    )


def assess_duration(view, binding) -> float:
    return times(view).assess


def assess_cost(view, binding) -> float:
    place = target_place(view, binding)
    return dwell_cost(view, binding["a"], place, times(view).assess) + failure_cost(view, "assess", binding["a"], (), place)


def plan_duration(view, binding) -> float:
    return times(view).plan


def home_leg(view, aircraft: str) -> tuple[str, str] | None:
    """The flight home of ``aircraft`` (``None`` when it is at the base)."""
    position, base = view.get(aircraft, "position"), view.get("Mission", "base")
    return None if position == base else (position, base)


def return_cost(view, binding) -> float:
    aircraft = binding["a"]
    leg = home_leg(view, aircraft)
    return 0.0 if leg is None else fly_cost(view, {"a": aircraft, "dest": leg[1]})


def return_duration(view, binding) -> float:
    aircraft = binding["a"]
    leg = home_leg(view, aircraft)
    return 0.0 if leg is None else fly_duration(view, {"a": aircraft, "dest": leg[1]})
