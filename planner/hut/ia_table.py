"""The HUT interdependence-analysis table (coactive design, the paper's Fig. 3) as data."""

from __future__ import annotations

from planner.ia import IATable, OPD, cell, table_from_rows


def hut_ia_table() -> IATable:
    """The HUT interdependence-analysis table (the paper's Fig. 3, as data).

    Columns are aircraft kinds (``member_attribute="kind"``), so it serves any team size.

    Returns:
        The table.
    """
    g, y, o, r = "green", "yellow", "orange", "red"
    return table_from_rows(
        members=("MAV", "UAV_Z", "UAV_ZD"),
        member_attribute="kind",
        stages=[
            ("planning", [
                ("plan_mission", "Allocate task locations and approve the plan (human operator)",
                 {"MAV": cell(g, r, 0.95), "UAV_Z": cell(r, o, support_capacity=0.5),
                  "UAV_ZD": cell(r, o, support_capacity=0.5)},
                 OPD(("team positions, weapons and data links on the MAV display",),
                     ("planned routes and task order of every UAV",),
                     ("operator assigns or vetoes task locations",))),
            ]),
            ("reconnaissance", [
                ("search", "Wide-area search of a task location",
                 {"MAV": cell(g, r, 0.8), "UAV_Z": cell(y, r, 0.9),
                  "UAV_ZD": cell(r, o, support_capacity=0.6)},
                 OPD(("sensor coverage and detections shared",),
                     ("search pattern and duration announced",),
                     ("operator can redirect the search area",))),
                ("identify", "Identify a detected target as critical",
                 {"MAV": cell(g, o, 0.9, 0.8), "UAV_Z": cell(y, r, 0.7), "UAV_ZD": cell(y, r, 0.6)},
                 OPD(("imagery of the detection sent to the MAV",),
                     ("UAV holds position until confirmation",),
                     ("operator confirms or rejects the identification",))),
            ]),
            ("attack", [
                ("suppress", "Destroy the SAM site defending a task location with a ground-attack missile",
                 {"MAV": cell(g, r, 0.85), "UAV_Z": cell(r, r), "UAV_ZD": cell(g, r, 0.85)},
                 OPD(("SAM site and its zones shown on the map",), ("launch announced",),
                     ("operator authorises or vetoes the launch",))),
                ("strike", "Fire ground-attack missiles at an identified target",
                 {"MAV": cell(g, r, 0.85), "UAV_Z": cell(r, r), "UAV_ZD": cell(g, r, 0.85)},
                 OPD(("weapon state and target lock shown",),
                     ("strike announced with a veto window",),
                     ("operator can veto or order the strike",))),
            ]),
            ("assessment", [
                ("assess", "Battle-damage assessment of a struck target",
                 {"MAV": cell(y, r, 0.7), "UAV_Z": cell(g, r, 0.9), "UAV_ZD": cell(y, r, 0.7)},
                 OPD(("post-strike imagery shared",), ("assessment time announced",),
                     ("operator orders a re-strike or release",))),
                ("return_to_base", "Fly home",
                 {"MAV": cell(g, r), "UAV_Z": cell(g, r), "UAV_ZD": cell(g, r)},
                 OPD(("position and route home shown",), ("return route announced",),
                     ("operator can hold an aircraft on station",))),
            ]),
        ],
    )
