"""Tables as Markdown and CSV, and the paper's: Table 1 (parameters used), Table 2 (fitted
values beside the paper's) and a combined table over the points of a sweep.

The one writer of tables is here: :func:`write_table` (Markdown with the CSV beside it) and
:func:`write_csv` (CSV alone), both atomic, on rows given as mappings of column -> value.
Markdown shows numbers to 5 significant digits and NaN/None as "—"; CSV keeps full precision
and writes NaN/None as empty fields.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from biaxial import params as run_params
from biaxial.failures import Failure
from biaxial.files import csv_text, write_text, write_texts

# Table 2 and sec. 4 of the paper, by magnitude (B = 10421/2, G = 1193/2 with S0 = 1).
PAPER_FIT = {"B": 5210.0, "G": 597.0, "s_max": 0.08, "A0": 0.0, "A_max": 271.0, "beta_A": 72.4,
             "A_max_over_2B": 0.026}
PAPER_FIT_DESCRIPTION = {
    "B": "bulk modulus (eq. 14; 2B = slope of sigma_v vs eps_v)",
    "G": "shear modulus (eq. 14; 2G S0 = initial slope of tau vs gamma)",
    "s_max": "maximum stress ratio tau/sigma_v (eq. 19)",
    "A0": "initial anisotropy (eq. 21)",
    "A_max": "maximum anisotropy (eqs. 20-21)",
    "beta_A": "anisotropy growth rate (eqs. 20-21)",
    "A_max_over_2B": "saturation of A/2B (eq. 24, Fig. 6)",
}
# The entries from the linear response of the packings (``biaxial moduli``), at the start.
LINEAR_RESPONSE_DESCRIPTION = {
    "B": "bulk modulus from the linear response of the packings (2B = dsigma_v/deps_v, eq. 15)",
    "G": "shear modulus from the linear response of the packings (2G S0 = dtau/dgamma, eq. 17)",
    "A0": "initial anisotropy from the linear response of the packings (A = dtau/deps_v, eq. 16)",
    "A0_over_2B": "initial A/2B from the linear response of the packings (eq. 24)",
}
# Table 1 and sec. 2.4 of the paper: the parameters' defaults (the parameter schema), for
# the parameters the paper gives.
PAPER_RUN_KEYS = ("n_particles", "r_min", "r_max", "density", "k", "gamma_p", "gamma_b",
                  "gamma_w", "p0", "dt_fraction")
_UNIT = re.compile(r"^(N|m|s|kg|J)(\^-?\d+)?(/(N|m|s|kg)(\^-?\d+)?)?$")

Row = Mapping[str, Any]


def unit_of(key: str) -> str:
    """Unit of a run parameter, read from its schema description ('' if dimensionless).

    Descriptions read "<meaning>, <unit>[; or , more] (<remark>)"; the unit is taken only if
    every word of it is an SI unit symbol.
    """
    head = run_params.describe(key).split(" (")[0]
    if ", " not in head:
        return ""
    candidate = re.split(r"[,;]", head.split(", ", 1)[1])[0].strip()
    words = candidate.split()
    return candidate if words and all(_UNIT.match(word) for word in words) else ""


def format_value(value: Any) -> str:
    """Numbers to 5 significant digits (integers in full), NaN/None as an em dash."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    if float(value).is_integer() and abs(value) < 1e9:
        return str(int(value))
    return f"{value:.5g}"


def markdown(columns: Sequence[str], rows: Sequence[Row]) -> str:
    """A GitHub-flavoured Markdown table (pipes inside cells escaped)."""

    def cell(value: Any) -> str:
        return format_value(value).replace("|", "\\|")

    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(cell(row.get(c)) for c in columns) + " |")
    return "\n".join(lines) + "\n"


def _columns(columns: Sequence[str] | None, rows: Sequence[Row]) -> Sequence[str]:
    return list(rows[0]) if columns is None and rows else list(columns or ())


def write_table(columns: Sequence[str] | None, rows: Sequence[Row], path_md: str | Path,
                title: str = "", appendix: str = "", body: str | None = None
                ) -> tuple[Path, Path]:
    """Write ``path_md`` (Markdown: optional title line, the table, optional appendix text)
    and the .csv beside it (the table only), both or neither.

    ``columns`` None: the keys of the first row. ``body`` replaces the Markdown table made
    from the rows (when the Markdown shows them differently, e.g. merged cells).
    """
    path_md = Path(path_md)
    columns = _columns(columns, rows)
    heading = f"{title}\n\n" if title else ""
    tail = f"\n{appendix}" if appendix else ""
    table = markdown(columns, rows) if body is None else body
    path_csv = path_md.with_suffix(".csv")
    write_texts({path_md: heading + table + tail, path_csv: csv_text(columns, rows)})
    return path_md, path_csv


def write_csv(columns: Sequence[str] | None, rows: Sequence[Row], path: str | Path) -> Path:
    """Write the rows as CSV (``columns`` None: the keys of the first row); returns the path."""
    write_text(csv_text(_columns(columns, rows), rows), path)
    return Path(path)


TABLE1_COLUMNS = ("parameter", "value", "unit", "paper", "description")
TABLE2_COLUMNS = ("parameter", "value", "ci_low", "ci_high", "spread", "unit", "paper",
                  "relative_difference", "description", "reason")


def table1(run_parameters: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Table 1: each run parameter with its unit, the paper's value if it gives one, meaning."""
    defaults = run_params.defaults()
    paper_run = {key: defaults[key] for key in PAPER_RUN_KEYS}
    return [
        {"parameter": key, "value": value, "unit": unit_of(key), "paper": paper_run.get(key),
         "description": run_params.describe(key)}
        for key, value in run_parameters.items()
    ]


def relative_difference(value: float, paper: float) -> float:
    """|value|/|paper| - 1 (magnitudes: the paper mixes sign conventions); NaN if paper is 0."""
    return abs(value) / abs(paper) - 1.0 if paper != 0.0 else math.nan


def table2(fit_record: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Table 2: fitted values with 95 % intervals and spread beside the paper's values, then
    the entries of the linear response (``<name>_linear_response``, beside the paper's value
    of ``<name>``; the paper's A0 = 0 for A0/2B) when the fit has them; an unidentified
    parameter has no value ("—" in Markdown, empty in CSV) and its reason."""
    from biaxial.fit.estimators import LINEAR_RESPONSE_METHOD
    from biaxial.fit.record import entries

    suffix = f"_{LINEAR_RESPONSE_METHOD}"
    rows = []
    for name, entry in entries(dict(fit_record)).items():
        base = name.removesuffix(suffix)
        paper = PAPER_FIT.get("A0" if base == "A0_over_2B" else base, math.nan)
        description = (LINEAR_RESPONSE_DESCRIPTION[base] if name.endswith(suffix)
                       else PAPER_FIT_DESCRIPTION.get(name, ""))
        rows.append({
            "parameter": name, "value": entry["value"], "ci_low": entry["ci_low"],
            "ci_high": entry["ci_high"], "spread": entry["spread"], "unit": entry["unit"],
            "paper": paper, "relative_difference": relative_difference(entry["value"], paper),
            "description": description, "reason": entry.get("reason") or "",
        })
    return rows


WINDOW_COLUMNS = ("parameter", "method", "window", "n_points", "value", "note")


def missing_text(fit_record: Mapping[str, Any]) -> str:
    """One Markdown line per protocol naming the failed seeds left out of the fit and their
    causes; empty when every realization ran (or for a record that predates the key)."""
    lines = []
    for protocol, causes in sorted(fit_record.get("missing_seeds", {}).items()):
        for seed, cause in sorted(causes.items(), key=lambda item: int(item[0])):
            lines.append(f"- {protocol}, seed {seed}: {Failure.from_cause(seed, cause).cause()}")
    if not lines:
        return ""
    return "Failed realizations, left out of the fit:\n\n" + "\n".join(lines) + "\n"


def window_table(fit_record: Mapping[str, Any]) -> str:
    """Markdown: how B, G and s_max depend on the fit window (``window_dependence``)."""
    rows = [{**row, "window": "[" + ", ".join(format_value(x) for x in row["window"]) + "]",
             "note": row.get("note", "")} for row in fit_record["window_dependence"]]
    return ("How the estimates depend on the fit window (eps_v for B, |gamma| for G and s_max):"
            "\n\n" + markdown(WINDOW_COLUMNS, rows))


def sweep_table(points: Sequence[tuple[str, Mapping[str, Any]]]
                ) -> tuple[list[str], list[dict[str, Any]]]:
    """Columns and rows over study points ``(label, fit record)``: the run parameters that
    differ between points, then each fitted parameter (and linear-response entry, where a
    point has them) with its 95 % interval and the reason it is unidentified
    (``<name>_reason``, empty where it is identified)."""
    run = [record["settings"].get("run_parameters", {}) for _, record in points]
    keys = sorted({key for parameters in run for key in parameters})
    varied = [key for key in keys if len({repr(p.get(key)) for p in run}) > 1]
    from biaxial.fit.record import entries

    names = list(dict.fromkeys(name for _, record in points for name in entries(dict(record))))
    columns = ["point", *varied, "n_realizations"]
    for name in names:
        columns += [name, f"{name}_ci_low", f"{name}_ci_high", f"{name}_reason"]
    rows = []
    for (label, record), parameters in zip(points, run, strict=True):
        row: dict[str, Any] = {"point": label, "n_realizations": record["n_realizations"]}
        row.update({key: parameters.get(key) for key in varied})
        found = entries(dict(record))
        for name in names:
            entry = found.get(name, {})
            row.update({name: entry.get("value"), f"{name}_ci_low": entry.get("ci_low"),
                        f"{name}_ci_high": entry.get("ci_high"),
                        f"{name}_reason": entry.get("reason") or ""})
        rows.append(row)
    rows.sort(key=lambda row: tuple(_sort_key(row[key]) for key in varied))
    return columns, rows


def _sort_key(value: Any) -> tuple[int, Any]:
    return (0, value) if isinstance(value, int | float) else (1, repr(value))


SWEEP_SUFFIXES = ("_ci_low", "_ci_high", "_reason")


def sweep_markdown(columns: Sequence[str], rows: Sequence[Row]) -> str:
    """The sweep table in Markdown, each fitted value as 'value [ci_low, ci_high]', an
    unidentified one as "—"; below the table, the reason of each unidentified value."""
    from biaxial.fit.record import unidentified_text

    merged = [c for c in columns if not c.endswith(SWEEP_SUFFIXES)]
    fitted = [c for c in merged if f"{c}_ci_low" in columns]
    text_rows, reasons = [], []
    for row in rows:
        text = {c: format_value(row.get(c)) for c in merged}
        for name in fitted:
            low, high = row.get(f"{name}_ci_low"), row.get(f"{name}_ci_high")
            if text[name] != "—" and format_value(low) != "—":
                text[name] += f" [{format_value(low)}, {format_value(high)}]"
            if text[name] == "—" and row.get(f"{name}_reason"):
                reasons.append(f"- {row['point']}: "
                               f"{unidentified_text(name, row[f'{name}_reason'])}")
        text_rows.append(text)
    table = markdown(merged, text_rows)
    if reasons:
        table += "\nUnidentified (—):\n\n" + "\n".join(reasons) + "\n"
    return table
