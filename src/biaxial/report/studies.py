"""A study's summary under ``results/studies/<study>/``: its sweep table, with each point
named by its readable name (``k=5000``, ``base``), and ``index.md``: every point with its name
(a link to its results), id, seed set, the parameters that vary in the study and its Table 2
values. A value that the fit could not identify (``"value": null`` in fit.json) is shown as
"—" with the fit's reason.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from biaxial import params
from biaxial.files import csv_text, write_text

UNIDENTIFIED = "—"


def varied_keys(parameter_sets: Sequence[Mapping[str, Any]]) -> list[str]:
    """The parameters (schema order) whose values differ between the given sets."""
    return [key for key in params.defaults()
            if len({repr(values.get(key)) for values in parameter_sets}) > 1]


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def fitted_text(entry: Mapping[str, Any]) -> str:
    """'value [ci_low, ci_high]' of a fit.json parameter entry, or '— (reason)'."""
    from biaxial.report.tables import format_value

    value = entry.get("value")
    if value is None or (isinstance(value, float) and math.isnan(value)):
        reason = entry.get("reason") or "no reason recorded"
        return f"{UNIDENTIFIED} ({reason})"
    text = format_value(value)
    low, high = entry.get("ci_low"), entry.get("ci_high")
    if format_value(low) != UNIDENTIFIED and format_value(high) != UNIDENTIFIED:
        text += f" [{format_value(low)}, {format_value(high)}]"
    return text


def failed_seeds_text(record: Mapping[str, Any]) -> str:
    """The failed seeds of a fit record, per protocol (``shear 20, 57``), or an empty cell."""
    parts = [f"{protocol} {', '.join(sorted(causes, key=int))}"
             for protocol, causes in sorted(record.get("missing_seeds", {}).items()) if causes]
    return "; ".join(parts)


def index_markdown(study: str, entries: Sequence[Mapping[str, Any]],
                   records: Sequence[Mapping[str, Any]]) -> str:
    """index.md of a study: ``entries`` (name, point, seed_set, parameters), in the study's
    order, and the fit records (``json.load`` of fit.json) of the same points."""
    from biaxial.report.tables import format_value

    varied = varied_keys([entry["parameters"] for entry in entries])
    fitted = list(records[0]["parameters"]) if records else []
    units = {name: records[0]["parameters"][name].get("unit") for name in fitted}
    heads = [f"{name} ({units[name]})" if units[name] not in (None, "", "1") else name
             for name in fitted]
    columns = ["point", "id", "seeds", *varied, "n_realizations", "failed seeds", *heads]
    lines = [f"# Study {study}", "",
             "Each point is named by the parameters in which it differs from the study's base "
             "(the config's `parameters` with the study's fixed values; `base` is the base "
             "itself) and links to its results for the study's seeds: figures, tables "
             "(`table1.md`, `table2.md`), ensembles and `fit.json`. Its full parameter set is "
             "`results/points/<id>/params.yaml`. Fitted values: value [95 % interval]; "
             f"{UNIDENTIFIED} where the fit could not identify the parameter, with its reason.",
             "", "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for entry, record in zip(entries, records, strict=True):
        cells = [f"[{entry['name']}]({entry['name']}/)", entry["point"], entry["seed_set"]]
        cells += [format_value(entry["parameters"][key]) for key in varied]
        cells.append(format_value(record.get("n_realizations")))
        cells.append(failed_seeds_text(record))
        cells += [fitted_text(record["parameters"].get(name, {})) for name in fitted]
        lines.append("| " + " | ".join(_cell(str(c)) for c in cells) + " |")
    return "\n".join(lines) + "\n"


def write_study_tables(study: str, entries: Sequence[Mapping[str, Any]],
                       fits: Sequence[str | Path], sweep_md: str | Path,
                       sweep_csv: str | Path, index: str | Path) -> None:
    """Write a study's sweep table (Markdown and CSV, points by name) and its index.md."""
    import json

    from biaxial.fit.record import read_fit
    from biaxial.report.tables import sweep_markdown, sweep_table

    records = [read_fit(path) for path in fits]  # checks every file; NaN for null
    columns, rows = sweep_table([(entry["name"], record)
                                 for entry, record in zip(entries, records, strict=True)])
    write_text(sweep_markdown(columns, rows), sweep_md)
    write_text(csv_text(columns, rows), sweep_csv)
    raw = [json.loads(Path(path).read_text()) for path in fits]
    write_text(index_markdown(study, entries, raw), index)


def study_entries(record: Mapping[str, Any], results: str | Path
                  ) -> tuple[list[dict[str, Any]], list[Path]]:
    """The entries (name, point, seed_set, parameters) of a workflow study, in the study's
    order, and their fit files, from its record (``results/studies/<study>/study.yaml``,
    read: ``seed_set`` and ``points``, name -> point id); the parameters are each point's
    ``<results>/points/<id>/params.yaml``."""
    from biaxial.files import read_yaml_mapping
    from biaxial.vocabulary import layout

    seed_set = record["seed_set"]
    results = Path(results)
    entries = [{"name": name, "point": point, "seed_set": seed_set,
                "parameters": read_yaml_mapping(results / layout.PARAMS_FILE.format(point=point),
                                                "point parameters")}
               for name, point in record["points"].items()]
    return entries, [results / layout.FIT.format(point=entry["point"], seedset=seed_set)
                     for entry in entries]
