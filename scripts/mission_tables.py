"""The renderers of ``scripts/figures.py`` for the mission line's team model, projections and
operators (docs/mission.md, docs/operators.md): the what-if calibration, the team model's table,
the MAV's work, the operators' figures of the mode experiment, the initiative ablations and sweep.
Pure functions of the stored JSON, as ``figure_tables`` (kept apart: that module is at its size limit)."""

from __future__ import annotations

import statistics

from figure_tables import _cell, signed, table

OPERATOR_COLUMNS = {"reports": "reports", "reallocations": "reallocations", "answered_accept": "answers: accept",
                    "answered_warn": "warn", "answered_counter": "counter", "answered_reject": "reject",
                    "advice_followed": "advice followed", "insisted": "insisted", "vetoes": "vetoes",
                    "faults": "faults seen", "trust_end": "trust at the end"}


def modes_operators(data: dict) -> str:
    """What the operators did per mission in the modes they act in, and the team's answers."""
    f = data["result"]
    rows = []
    for mode in ("following", "mixed"):
        stats = f["operator_stats"].get(mode) or {}
        rows.append([mode, *(f"{stats[k]:.2f}" if k in stats else "-" for k in OPERATOR_COLUMNS)])
    return table(["per mission", *OPERATOR_COLUMNS.values()], rows) + "\n"


def whatif_calibration(data: dict) -> str:
    c = data["result"]
    rows = [[f"{r['from']:.1f}-{r['to']:.1f}", str(r["n"]), f"{r['predicted']:.2f}", f"{r['observed']:.2f}"]
            for r in c["bins"]]
    e, loss = c["end_time_error"], c["loss_soon"]
    timing = ("no projection predicted a success that came" if e["mean"] is None else
              f"predicted minus actual {signed(e['mean'], e['se'], 0)} s (mean absolute error "
              f"{c['end_time_abs_error']:.0f} s, n = {e['n']})")
    return (f"`python scripts/whatif_calibration.py --missions {c['missions']}` (seeds {c['seeds'][0]}-{c['seeds'][1]}, "
            f"autonomous, random events; projections of {c['rollouts']} rollouts to the mission's end at "
            f"{', '.join(f'{t:g}' for t in c['at'])} s; {c['projections']} projections):\n\n"
            + table(["predicted P(success)", "projections", "mean predicted", "observed success"], rows)
            + f"\n\n- Brier score {c['brier']:.3f} against {c['brier_base_rate']:.3f} for always predicting the "
              f"base rate ({100 * c['success_rate']:.0f} % of these missions succeed).\n"
              f"- Time of success, where the mission and at least one rollout succeeded: {timing}.\n"
              f"- Each aircraft's loss within the next {c['loss_horizon']:g} s: predicted "
              f"{loss['predicted_mean']:.3f} on average, observed {loss['observed_rate']:.3f} "
              f"({loss['pairs']} aircraft-projections; Brier {loss['brier']:.3f}, base rate {loss['brier_base_rate']:.3f}).\n")


def _value(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (list, tuple)):
        return ", ".join(_value(v) for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def team_model_table(data: dict) -> str:
    """Every parameter of the team model, with its source (presets and jitter in tables of
    their own)."""
    rows = data["result"]["rows"]
    plain = [r for r in rows if not r["section"].startswith(("presets.", "jitter"))]
    out = [table(["section", "parameter", "value", "source"],
                 [[r["section"], f"`{r['name']}`", _value(r["value"]), _cell(r["source"])] for r in plain])]
    presets = sorted({r["section"].split(".", 1)[1] for r in rows if r["section"].startswith("presets.")},
                     key=lambda p: ["careful", "hurried", "risk-taking"].index(p) if p in
                     ("careful", "hurried", "risk-taking") else 9)
    names = [r["name"] for r in rows if r["section"] == f"presets.{presets[0]}"]
    value = {(r["section"], r["name"]): r for r in rows}
    preset_rows = []
    for name in names:
        cells = [value[(f"presets.{p}", name)] for p in presets]
        sources = sorted({c["source"] for c in cells})
        preset_rows.append([f"`{name}`", *[_value(c["value"]) for c in cells], _cell("; ".join(sources))])
    out.append(table(["preset parameter", *presets, "source"], preset_rows))
    jitter = [r for r in rows if r["section"] == "jitter"]
    out.append(table(["jittered parameter", "how", "s", "lowest", "highest"],
                     [[f"`{r['name']}`", *[_value(v) for v in r["value"]]] for r in jitter]))
    return "\n\n".join(out) + "\n"


def mav_tasks(data: dict) -> str:
    """How often the first plan gives the MAV work, and what sending it costs where it does not."""
    f = data["result"]
    s = f["summary"]
    rows = [[str(r["seed"]), ", ".join(r["plan"]["mav_work"]) or "stays home", f"{r['plan']['cost']:.2f}",
             f"{r['plan']['makespan']:.0f}", r["nearest"],
             f"{r['mav_first']['cost'] - r['plan']['cost']:+.2f}" if r["mav_first"] else "no plan",
             f"{r['mav_first']['makespan'] - r['plan']['makespan']:+.0f}" if r["mav_first"] else "no plan"]
            for r in f["rows"] if r["plan"]]
    line = f"The first plan gives the MAV work in {s['mav_works']} of {s['seeds']} scenarios."
    if s["home_extra_cost"]:
        cost, span = s["home_extra_cost"], s["home_extra_makespan"]
        line += (f" Where it keeps the MAV home ({s['mav_home']}), the best plan that sends it first to the "
                 f"nearest task location costs {statistics.median(cost):+.2f} more (median; {min(cost):+.2f} to "
                 f"{max(cost):+.2f}) and takes {statistics.median(span):+.0f} s longer (median; {min(span):+.0f} "
                 f"to {max(span):+.0f} s).")
    return line + "\n\n" + table(["seed", "the MAV's work", "cost", "makespan, s", "nearest", "MAV first: cost",
                                  "makespan, s"], rows) + "\n"


def _paired_cell(d: dict | None, digits: int = 2) -> str:
    """A paired difference +- its standard error; with its count where pairs were dropped (times
    of missions both succeeded), and no standard error from a single pair."""
    if d is None or d.get("mean") is None:
        return "-"
    if d.get("n") == 1:
        return f"{d['mean']:+.{digits}f} (n = 1)"
    return signed(d["mean"], d["se"], digits)


def initiative_ablations(data: dict) -> str:
    a = data["result"]["ablations"]
    rows = []
    for label, c in a["cells"].items():
        rows.append([label, f"{c['successes']}/{c['missions']}",
                     "-" if c["time_successful"] is None else f"{c['time_successful']:.0f}",
                     f"{c['mav_lost']}", f"{c['missiles']:.2f}",
                     _paired_cell(c.get("success - mixed")), _paired_cell(c.get("success - autonomous")),
                     _paired_cell(c.get("time - autonomous (both successful)"), 0)])
    return (f"The experiment's first {a['operators']} operators x {a['episodes']} episodes (seeds from {a['seed']}), "
            "mixed mode, one mechanism off at a time; paired differences +- their standard errors:\n\n"
            + table(["mixed mode", "success", "time of successes (s)", "MAV lost", "missiles",
                     "success - the experiment's mixed", "success - autonomous",
                     "time - autonomous, both successful (s)"], rows) + "\n")


def initiative_sizes(data: dict) -> str:
    s = data["result"]["sizes"]
    rows = []
    for c in s["cells"]:
        auto = c["autonomous"]
        rows.append([f"{c['uavs']} ({c['formations']})", f"{c['successes']}/{c['missions']}",
                     f"{auto['successes']}/{auto['missions']}", _paired_cell(c["success - autonomous"]),
                     _paired_cell(c["time - autonomous (both successful)"], 0),
                     f"{c['uavs_lost']:.2f} / {auto['uavs_lost']:.2f}", f"{c['mav_lost']} / {auto['mav_lost']}"])
    return (f"{s['operators']} operators x {s['episodes']} episodes per team size (seeds from {s['seed']}, the seeded "
            "enemy), mixed mode with the team's evaluation of commands, against autonomy flown by the same team on the "
            "same missions (paired, +- SE):\n\n"
            + table(["UAVs (formations)", "mixed success", "autonomous success", "success, mixed - autonomous",
                     "time, mixed - autonomous, both successful (s)", "UAVs lost per mission, mixed / autonomous",
                     "MAV lost, mixed / autonomous"], rows) + "\n")


def initiative_sweep(data: dict) -> str:
    s = data["result"]["sweep"]
    auto = s["autonomous"]
    rows = []
    for c in s["grid"]:
        base = auto[str(c["error_scale"])]
        rows.append([f"{c['coverage']:g}", f"{c['error_scale']:g}", f"{c['successes']}/{c['missions']}",
                     f"{base['successes']}/{base['missions']}", _paired_cell(c["success - autonomous"]),
                     _paired_cell(c["time - autonomous (both successful)"], 0),
                     f"{c['mav_lost']} / {base['mav_lost']}"])
    windows = []
    for w in s["veto_windows"]:
        windows.append([f"{w['veto_window']:g}", f"{w['successes']}/{w['missions']}",
                        _paired_cell(w["success - autonomous"]), _paired_cell(w["time - autonomous (both successful)"], 0)])
    return (f"{s['operators']} operators x {s['episodes']} episodes per cell (seeds from {s['seed']}), mixed mode "
            "with the team's evaluation of commands, against autonomy on the same missions (paired, +- SE):\n\n"
            + table(["feed coverage", "picture error scale", "mixed success", "autonomous success",
                     "success, mixed - autonomous", "time, mixed - autonomous, both successful (s)",
                     "MAV lost, mixed / autonomous"], rows)
            + "\n\nThe veto window (coverage and errors at the team model's defaults):\n\n"
            + table(["veto window (s)", "mixed success", "success, mixed - autonomous",
                     "time, mixed - autonomous, both successful (s)"], windows) + "\n")
