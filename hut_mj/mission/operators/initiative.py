"""What a simulated operator may take the initiative on, read from its display (parameters:
``team_model.toml`` ``initiative``); pure functions, no state and no draws.

* :func:`reports`: the sites the pilot's off-board feed shows that the team's picture lacks or
  misplaces (``Display.unknown``) and that matter now: within ``relevance`` m of a leg an
  aircraft flies or will fly to its next planned place, or of a planned station.
* :func:`hard_location`: the paper's Fig. 12 reallocation: a task location still to search that
  the aircraft planned for it would reach later by more than ``hard_margin`` s than the MAV,
  when the MAV has no task of its own to do first; the pilot gives it to the MAV (``assign``).
* :func:`practised`: an operator's parameters after N episodes of practice (Heathcote, Brown &
  Mewhort 2000: RT_N = A + B exp(-alpha N)): every reaction time scaled by
  ``(1 - share) + share exp(-alpha (N - 1))``, and lapses and misjudgements by the same factor.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from hut_mj.mission.display import Display
from hut_mj.mission.team_model import TEAM_MODEL, TeamModel
from hut_mj.mission.world import KIND_OF_AIRFRAME, TRANSIT_SPEED

#: The airframe of each kind an aircraft's view names.
AIRFRAME_OF_KIND = {kind: airframe for airframe, kind in KIND_OF_AIRFRAME.items()}

#: The activities that are work at a station (not flights).
_WORK = ("search", "search_escorted", "identify", "identify_confirmed", "strike", "suppress", "assess")


def _legs(display: Display) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every aircraft's leg from where it is to its next planned place, and every planned
    station as a leg of no length."""
    legs = []
    for view in display.aircraft:
        if not view.alive:
            continue
        here = np.array([view.x, view.y])
        upcoming = ([view.doing] if view.doing is not None else []) + list(display.plan.get(view.name, ()))
        first = True
        for activity in upcoming:
            place = activity.place
            if place not in display.stations:
                continue
            station = np.asarray(display.stations[place], float)
            if first:
                legs.append((here, station))
                first = False
            legs.append((station, station))
    return legs


def _distance_to_leg(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    length = float(ab @ ab)
    t = 0.0 if length == 0.0 else min(1.0, max(0.0, float((point - a) @ ab) / length))
    return float(np.linalg.norm(point - (a + t * ab)))


def reports(display: Display, model: TeamModel = TEAM_MODEL) -> list[tuple[str, float, float]]:
    """The sites worth reporting now (see the module docstring), nearest to a leg first.

    Returns:
        (unit name, x, y) per site.
    """
    relevance = float(model.value("initiative", "relevance"))
    legs = _legs(display)
    out = []
    for name, (x, y) in display.unknown.items():
        point = np.array([x, y])
        near = min((_distance_to_leg(point, a, b) for a, b in legs), default=math.inf)
        if near <= relevance:
            out.append((near, name, float(x), float(y)))
    return [(name, x, y) for _, name, x, y in sorted(out)]


def hard_location(display: Display, pilot: str = "MAV", model: TeamModel = TEAM_MODEL) -> str | None:
    """The task location the pilot would take for the MAV (see the module docstring), or
    ``None``.

    The MAV must be alive, linked and free (doing nothing but loitering or flying home, with no
    work planned). A task location's planned aircraft is the first with a planned search of it;
    its arrival is estimated as its distance over its transit speed, after what it does first
    (each earlier planned place's leg); the MAV's as its straight distance at its transit
    speed. The location it beats by the most, by more than ``hard_margin`` s, is returned.
    """
    margin = float(model.value("initiative", "hard_margin"))
    try:
        mav = display.aircraft_named(pilot)
    except KeyError:
        return None
    planned_work = [a for a in display.plan.get(pilot, ()) if a.kind in _WORK]
    if not mav.alive or not mav.link or planned_work or (mav.doing is not None and mav.doing.kind in _WORK):
        return None
    if mav.doing is not None and mav.doing.source == "operator":
        return None
    best, gain = None, margin
    for view in display.aircraft:
        if view.name == pilot or not view.alive:
            continue
        at = np.array([view.x, view.y])
        eta = 0.0
        speed = TRANSIT_SPEED[AIRFRAME_OF_KIND[view.kind]]
        upcoming = ([view.doing] if view.doing is not None else []) + list(display.plan.get(view.name, ()))
        for activity in upcoming:
            place = activity.place
            if place not in display.stations:
                continue
            station = np.asarray(display.stations[place], float)
            eta += float(np.linalg.norm(station - at)) / speed
            at = station
            if activity.kind in ("search", "search_escorted"):
                mine = float(np.hypot(station[0] - mav.x, station[1] - mav.y)) / TRANSIT_SPEED[AIRFRAME_OF_KIND[mav.kind]]
                if eta - mine > gain:
                    best, gain = place, eta - mine
    return best


#: The reaction-time parameters practice shortens.
PRACTISED_TIMES = ("judge_mean", "judge_sd", "notice_mean", "coordination_scale", "execution_mean")


def practice_factor(episode: int, model: TeamModel = TEAM_MODEL) -> float:
    """``(1 - share) + share exp(-alpha (episode - 1))``: 1 in the first episode."""
    if not isinstance(episode, int) or isinstance(episode, bool) or episode < 1:
        raise ValueError(f"an episode is counted from 1, got {episode!r}")
    p = model.values("practice")
    return (1.0 - p["share"]) + p["share"] * math.exp(-p["alpha"] * (episode - 1))


def practised(params, episode: int, model: TeamModel = TEAM_MODEL):
    """``params`` (``OperatorParams``) after ``episode - 1`` episodes of practice (see the
    module docstring)."""
    f = practice_factor(episode, model)
    changes = {name: getattr(params, name) * f for name in PRACTISED_TIMES}
    changes["lapse"] = params.lapse * f
    changes["base_accuracy"] = 1.0 - (1.0 - params.base_accuracy) * f
    return replace(params, **changes)
