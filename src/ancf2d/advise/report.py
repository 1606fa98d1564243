"""What ``ancf2d advise`` reports: the JSON report, the table, the chart and the chosen scene.

:func:`build_report` turns a searched advisor into the JSON report (package docstring,
"Output"), :func:`format_table` into text, :func:`plot_chart` into the work-precision chart
(markers and colours of the families from the element registry), :func:`write_scene` writes
the chosen scene as TOML (:func:`dumps_toml`) atomically.
"""

from __future__ import annotations

import json
import math
import re

__all__ = ["build_report", "dumps_toml", "format_table", "level_dict", "plot_chart",
           "write_scene"]


def build_report(advisor):
    """The JSON-serialisable report of a searched :class:`~.search.Advisor` (package
    docstring, "Output")."""

    def model(level):
        if level is None:
            return None
        c, index, run, e = level
        raw = run.spec.raw
        mesh = {k: v for k, v in raw["mesh"].items() if k != "element"}
        return {"element": c.element, "mesh": mesh, "label": run.spec.mesh_label,
                "analysis": raw["analysis"], "estimated_error": e,
                "wall_time_s": run.wall_time_s, "dofs": run.spec.dofs,
                "trusted": c.trusted, "kind": c.kind}

    chosen = advisor.best
    candidates = []
    eligible = {(id(x.candidate), x.index) for x in advisor.eligible()}
    limit = chosen.run.wall_time_s if chosen else -math.inf
    for c in advisor.candidates:
        levels = []
        for run in c.abandoned:
            level = level_dict(run, None, False, False)
            level.update(in_decision=False, chosen=False, abandoned=True)
            levels.append(level)
        space = c.space_sequence()
        for index, run in enumerate(c.space_runs):
            e = c.errors[index] if index < len(c.errors) and run in space else None
            trusted = c.trusted and c.confirmed and e is not None
            entry = level_dict(run, e, trusted, (id(c), index) in eligible)
            # the levels the choice rests on: the chosen one and every cheaper estimate
            entry["in_decision"] = trusted and run.wall_time_s <= limit
            entry["chosen"] = chosen is not None and chosen.run is run
            levels.append(entry)
        entry = {"element": c.element, "kind": c.kind, "mapping": c.mapping,
                 "trusted": c.trusted, "reference": c.is_reference, "status": c.status,
                 "flags": c.flags,
                 "method": c.space_est.method if c.space_est else None,
                 "order": c.space_est.order if c.space_est else None,
                 "orders": c.space_est.orders if c.space_est else [],
                 "limit_difference": c.limit_difference, "levels": levels}
        if advisor.dynamic:
            offset, runs = c.time_sequence()
            est = c.time_est
            time_levels = []
            for j, run in enumerate(c.time_runs):
                e = None
                if est is not None and not run.failed and 0 <= j - offset < len(est.errors):
                    e = est.errors[j - offset]
                level = level_dict(run, e, bool(est and est.trusted), False)
                level["in_decision"] = level["chosen"] = False
                time_levels.append(level)
            entry["time"] = {"levels": time_levels, "order": est.order if est else None,
                             "trusted": bool(est and est.trusted),
                             "chosen_step": None if c.star is None
                             else c.time_runs[c.star].spec.step,
                             "time_error": c.time_error,
                             "checked_on_mesh": {str(k): v for k, v in c.verified.items()}}
        candidates.append(entry)
    reference = None
    if advisor.reference is not None:
        ref = advisor.reference
        last = ref.limit[-1]
        reference = {"element": ref.element, "claimed_error": ref.claim,
                     "limit_displacement": [float(last[0]), float(last[1])]}
    status = "ok" if chosen else "no candidate meets the tolerance within the budget"
    return {"tol": advisor.tol, "probe": advisor.probe, "chosen": model(chosen),
            "candidates": candidates, "best": model(chosen or advisor.best_effort()),
            "reference": reference, "status": status, "notes": advisor.notes,
            "analysis": advisor.scene.analysis.type, "elapsed_s": advisor.elapsed()}


def level_dict(run, e, trusted, eligible):
    """One level of the report (a run with its estimate)."""
    last = run.value[-1] if run.value is not None else None
    return {"mesh": {k: v for k, v in run.spec.raw["mesh"].items() if k != "element"},
            "label": run.spec.mesh_label, "step": run.spec.step,
            "step_label": run.spec.step_label, "dofs": run.spec.dofs,
            "estimated_error": e, "trusted": bool(trusted), "eligible": bool(eligible),
            "wall_time_s": run.wall_time_s, "elapsed_s": run.elapsed_s,
            "displacement": None if last is None else [float(last[0]), float(last[1])],
            "failed": run.failed}


# TOML, table, chart

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key):
    return key if _BARE_KEY.match(key) else json.dumps(key, ensure_ascii=False)


def _toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot write {value!r} to TOML")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}"
                                for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _is_table_array(value):
    return isinstance(value, list) and value and all(isinstance(v, dict) for v in value)


def _toml_table(lines, path, table):
    scalars = {k: v for k, v in table.items()
               if not (isinstance(v, dict) and any(isinstance(x, (dict, list)) for x in
                                                   v.values()))
               and not _is_table_array(v)}
    for key, value in scalars.items():
        lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
    for key, value in table.items():
        if key in scalars:
            continue
        name = f"{path}.{_toml_key(key)}" if path else _toml_key(key)
        if _is_table_array(value):
            for entry in value:
                lines += ["", f"[[{name}]]"]
                _toml_table(lines, name, entry)
        else:
            lines += ["", f"[{name}]"]
            _toml_table(lines, name, value)


def dumps_toml(data, comment=""):
    """TOML text of plain scene data (dicts, lists, str, int, float, bool).

    Top-level tables become ``[table]`` sections, lists of tables ``[[array]]`` entries, small
    tables of plain values (``mesh.rectangle``) inline tables; ``comment`` lines start the file.
    """
    lines = [f"# {line}" if line else "#" for line in comment.splitlines()]
    top = {k: v for k, v in data.items() if not isinstance(v, dict) and not _is_table_array(v)}
    for key, value in top.items():
        lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
    for key, value in data.items():
        if key in top:
            continue
        if _is_table_array(value):
            for entry in value:
                lines += ["", f"[[{_toml_key(key)}]]"]
                _toml_table(lines, _toml_key(key), entry)
        else:
            lines += ["", f"[{_toml_key(key)}]"]
            _toml_table(lines, _toml_key(key), value)
    return "\n".join(lines).lstrip("\n") + "\n"


def _write_atomic(path, write):
    """Write through a temporary file in the target folder and a rename (see io.atomic)."""
    from ..io.atomic import write_with

    write_with(path, write)


def write_scene(path, raw, comment=""):
    """Write a scene's raw data as TOML (atomically)."""
    text = dumps_toml(raw, comment)

    def write(temporary):
        with open(temporary, "w", encoding="utf-8") as stream:
            stream.write(text)

    _write_atomic(path, write)


def format_table(report):
    """The report as text: every candidate and level, the choice."""
    lines = [f"advise: probe {report['probe']!r}, tol {report['tol']:g}, "
             f"{report['analysis']} analysis ({report['elapsed_s']:.1f} s of runs)"]
    header = (f"{'element':<8} {'mesh':<9} {'step':<12} {'DOF':>7} {'est. error':>11} "
              f"{'trust':<6} {'wall s':>9}  note")
    lines += [header, "-" * len(header)]
    chosen = report["chosen"]
    for c in report["candidates"]:
        rows = []
        for level in (c.get("time") or {}).get("levels", []):
            rows.append((level, "time study"))
        rows += [(level, "") for level in c["levels"]]
        for level, note in rows:
            e = level["estimated_error"]
            err = "—" if e is None else f"{e:.2e}"
            trust = "yes" if level["trusted"] else "no"
            wall = "—" if level["wall_time_s"] is None else f"{level['wall_time_s']:.4f}"
            mark = ""
            if level["chosen"]:
                mark = "<== chosen"
            elif level["eligible"]:
                mark = "meets tol"
            if level.get("abandoned") and not level["failed"]:
                mark = "abandoned: meshes restarted at a shorter step"
            if level["failed"]:
                mark = f"failed: {level['failed']}"
            text = " ".join(x for x in (note, mark) if x)
            lines.append(f"{c['element']:<8} {level['label']:<9} "
                         f"{level['step_label'] or '—':<12} {level['dofs']:>7} {err:>11} "
                         f"{trust:<6} {wall:>9}  {text}")
        info = [c["status"]] + c["flags"]
        if c["reference"]:
            info.insert(0, "reference")
        if c["mapping"]:
            info.append(c["mapping"])
        order = f", order {c['order']:.2f}" if c["order"] is not None else ""
        lines.append(f"  {c['element']}: {c['method']}{order}; " + "; ".join(x for x in info if x))
    for note in report["notes"]:
        lines.append(f"  {note}")
    if chosen:
        step = f", {_step_text(chosen)}" if report["analysis"] == "dynamic" else ""
        lines.append(f"chosen: {chosen['element']} {chosen['label']}{step}, {chosen['dofs']} "
                     f"DOF, estimated error {chosen['estimated_error']:.2e} <= "
                     f"{report['tol']:g}, solver time {chosen['wall_time_s']:.4f} s")
    else:
        best = report["best"]
        lines.append(f"no candidate meets tol {report['tol']:g} within the budget")
        if best:
            lines.append(f"best found: {best['element']} {best['label']}, estimated error "
                         f"{best['estimated_error']:.2e}"
                         f"{'' if best['trusted'] else ' (not trusted)'}, solver time "
                         f"{best['wall_time_s']:.4f} s")
    return "\n".join(lines)


def _step_text(chosen):
    a = chosen["analysis"]
    return f"rtol={a['rtol']:.0e}" if a["integrator"] == "rk45" else f"dt={a['dt']:.3g}"


def plot_chart(report, path):
    """Work-precision chart: estimated error against solver time, one line per family."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..elements.registry import get_element

    fig, ax = plt.subplots(figsize=(7, 5))
    for c in report["candidates"]:
        points = [(lv["wall_time_s"], lv["estimated_error"], lv["trusted"])
                  for lv in c["levels"] if lv["estimated_error"] is not None
                  and lv["wall_time_s"] is not None]
        if not points:
            continue
        times = [max(p[0], 1e-6) for p in points]
        errors = [max(p[1], 1e-16) for p in points]
        family = get_element(c["element"])
        color, marker = family.color, family.marker
        ax.loglog(times, errors, "-", color=color, alpha=0.6)
        for t, e, p in zip(times, errors, points, strict=True):
            ax.loglog([t], [e], marker, color=color,
                      markerfacecolor=color if p[2] else "none")
        label = c["element"] + ("" if c["trusted"] else " (not trusted)")
        ax.plot([], [], marker + "-", color=color, label=label)
    ax.axhline(report["tol"], color="k", linestyle="--", linewidth=1, label="tol")
    chosen = report["chosen"]
    if chosen:
        ax.loglog([max(chosen["wall_time_s"], 1e-6)], [max(chosen["estimated_error"], 1e-16)],
                  "*", color="k", markersize=16, markerfacecolor="gold",
                  label=f"chosen: {chosen['element']} {chosen['label']}")
    ax.set_xlabel("solver wall time (s)")
    ax.set_ylabel("estimated relative error of the probe")
    ax.set_title(f"ancf2d advise: probe {report['probe']}, tol {report['tol']:g} "
                 "(hollow: not trusted)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()

    def write(temporary):
        fig.savefig(temporary, dpi=120, format="png")

    try:
        _write_atomic(path, write)
    finally:
        plt.close(fig)

