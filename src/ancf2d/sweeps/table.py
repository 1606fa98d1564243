"""The table of a sweep: one row per case, as CSV (``sweep.csv``), JSON, text or a DataFrame."""

from __future__ import annotations

import csv
import io

from .cases import Case, value_text


def _final(displacement):
    """The last [ux, uy] of a probe (dynamic results give a list of samples)."""
    if displacement and isinstance(displacement[0], list):
        return displacement[-1]
    return displacement


def table_rows(cases: list[Case], outcomes: list[dict]) -> list[dict]:
    """One row per case: the table of the sweep.

    Columns: ``case`` (index), ``scene`` (the base scene, only in a sweep of several), the
    varied keys (dotted; in a sweep of several base scenes every key varied by any of them,
    ``None`` where a case's part does not vary it), ``status`` (``ok`` / ``input-error`` /
    ``solver-failure``), ``message`` (empty if ok), ``<probe>.ux`` and ``<probe>.uy`` for every
    probe (m; dynamic runs: at the end time), ``dofs``, the solver's stats by their results
    names except ``wall_time_s``, which is called ``solver_time_s`` here (s), ``wall_time_s``
    (the case's whole time on its worker, s) and ``hash``. A value a row lacks (a failed
    case's probes) is ``None``.
    """
    several = any(case.base is not None for case in cases)
    varied = list(dict.fromkeys(key for case in cases for key in case.values))
    rows, extra = [], {}
    for case, outcome in zip(cases, outcomes, strict=True):
        row = {"case": case.index}
        if several:
            row["scene"] = case.base
        row.update({key: case.values.get(key) for key in varied})
        row.update(status=outcome["status"], message=outcome["message"])
        results = outcome["results"] or {}
        measured = {}
        for name, probe in results.get("probes", {}).items():
            ux, uy = _final(probe["displacement"])
            measured[f"{name}.ux"], measured[f"{name}.uy"] = ux, uy
        if results:
            measured["dofs"] = results["dofs"]
        for key, value in results.get("stats", {}).items():
            measured["solver_time_s" if key == "wall_time_s" else key] = value
        for key in measured:
            extra.setdefault(key, None)
        rows.append((row, measured, outcome["wall_time_s"], case.hash))
    table = []
    for row, measured, wall, digest in rows:
        table.append({**row, **{k: measured.get(k) for k in extra}, "wall_time_s": wall,
                      "hash": digest})
    return table


def csv_text(rows: list[dict]) -> str:
    """The table as CSV: numbers exactly (``repr``), lists as JSON, ``None`` empty."""
    if not rows:
        return ""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    columns = list(rows[0])
    writer.writerow(columns)
    for row in rows:
        writer.writerow(["" if row[c] is None else value_text(row[c]) for c in columns])
    return buffer.getvalue()


def format_table(rows: list[dict]) -> str:
    """An aligned text table of the main columns (for a person)."""
    if not rows:
        return "(no cases)"
    skip = {"message", "hash"}
    columns = [c for c in rows[0] if c not in skip]

    def cell(value):
        if value is None:
            return "-"
        if isinstance(value, float):
            return f"{value:.8g}"
        return value_text(value)

    cells = [[cell(row[c]) for c in columns] for row in rows]
    widths = [max(len(c), *(len(r[i]) for r in cells)) for i, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths, strict=True))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths, strict=True)) for r in cells]
    for row in rows:
        if row["message"]:
            lines.append(f"case {row['case']}: {row['status']}: {row['message']}")
    return "\n".join(lines)


def as_table(rows):
    """The rows as a pandas DataFrame if pandas is installed, else the list itself."""
    try:
        import pandas
    except ImportError:
        return rows
    return pandas.DataFrame(rows)
