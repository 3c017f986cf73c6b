"""The fit record on disk: ``fit.json`` (read by predict, figures, tables and the database)
and ``fit.csv`` beside it (one row per parameter). NaN is written as JSON null.

``missing_seeds`` names, per protocol, the seeds whose realization failed and why (seed ->
stage, exit code, message; empty when every realization ran): the fit is of the others.

Each parameter entry holds ``value``, ``ci_low``, ``ci_high``, ``spread``, ``unit``, ``method``
and ``reason``. An unidentified parameter has ``"value": null`` (and a null interval and
spread) and its cause in ``reason``; an identified one has ``"reason": null``. In fit.csv an
unidentified parameter has an empty value and its reason.

With a moduli ensemble, ``linear_response`` holds the entries from the linear response of the
packings (``B``, ``G``, ``A0``, ``A0_over_2B``; ``"method": "linear_response"``) with their
``n_realizations`` and bootstrap settings. fit.csv, Table 2 and the database name them
``<name>_linear_response`` (:func:`entries`), beside the fitted ones of the same name.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from biaxial.errors import InputFileError
from biaxial.files import csv_text, write_texts

CSV_COLUMNS = ("parameter", "value", "ci_low", "ci_high", "spread", "unit", "method", "reason")
PARAMETER_KEYS = ("value", "ci_low", "ci_high", "spread", "unit", "method")  # required on read


def _to_json(value: Any) -> Any:
    """Plain JSON types: NaN/inf floats to None, numpy scalars to Python, recursively."""
    if isinstance(value, dict):
        return {str(key): _to_json(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_to_json(item) for item in value]
    if hasattr(value, "item"):  # numpy scalar
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _from_json(value: Any) -> Any:
    """Inverse of the NaN handling for the numbers of a parameter entry."""
    return math.nan if value is None else value


def entries(record: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Every entry of a fit record by its name in the tables and the database: the fitted
    parameters, then those of the ``linear_response`` block (if any) as
    ``<name>_linear_response``."""
    from biaxial.fit.estimators import LINEAR_RESPONSE_METHOD

    block = record.get(LINEAR_RESPONSE_METHOD, {}).get("parameters", {})
    return {**record["parameters"],
            **{f"{name}_{LINEAR_RESPONSE_METHOD}": entry for name, entry in block.items()}}


def csv_rows(record: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per entry of :func:`entries` (columns ``CSV_COLUMNS``)."""
    return [{"parameter": name, **{key: entry.get(key) for key in CSV_COLUMNS[1:]}}
            for name, entry in entries(record).items()]


def write_fit(record: dict[str, Any], path: str | Path) -> Path:
    """Write ``path`` (JSON) and the CSV beside it (same stem), both or neither; returns the
    CSV path."""
    path = Path(path)
    csv_path = path.with_suffix(".csv")
    write_texts({path: json.dumps(_to_json(record), indent=2, allow_nan=False) + "\n",
                 csv_path: csv_text(CSV_COLUMNS, csv_rows(record))})
    return csv_path


def read_fit(path: str | Path) -> dict[str, Any]:
    """Read a fit.json; null numbers become NaN. InputFileError names the file and the key."""
    path = Path(path)
    try:
        record = json.loads(path.read_text())
    except OSError as exc:
        raise InputFileError(f"fit file {str(path)!r} cannot be read: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise InputFileError(f"fit file {str(path)!r} is not valid JSON: {exc}") from None
    for key in ("n_realizations", "S0", "settings", "parameters", "window_dependence"):
        if not isinstance(record, dict) or key not in record:
            raise InputFileError(f"fit file {str(path)!r} lacks the key {key!r}")
    from biaxial.fit.estimators import LINEAR_RESPONSE, LINEAR_RESPONSE_METHOD, PARAMETERS

    expected = [(name, record["parameters"].get(name)) for name in PARAMETERS]
    if LINEAR_RESPONSE_METHOD in record:
        block = record[LINEAR_RESPONSE_METHOD]
        found = block.get("parameters", {}) if isinstance(block, dict) else {}
        expected += [(f"{name}_{LINEAR_RESPONSE_METHOD}", found.get(name)) for name in LINEAR_RESPONSE]
    for name, entry in expected:
        if not isinstance(entry, dict) or any(key not in entry for key in PARAMETER_KEYS):
            raise InputFileError(f"fit file {str(path)!r}: parameter {name!r} is missing or incomplete")
        for key in ("value", "ci_low", "ci_high", "spread"):
            entry[key] = _from_json(entry[key])
            if isinstance(entry[key], bool) or not isinstance(entry[key], int | float):
                raise InputFileError(f"fit file {str(path)!r}: {name}.{key} is not a number")
        reason = entry.setdefault("reason", None)
        if not math.isfinite(entry["value"]) and not (isinstance(reason, str) and reason):
            raise InputFileError(f"fit file {str(path)!r}: parameter {name!r} has neither a "
                                 "value nor a reason why it is unidentified")
    return record


def unidentified_text(name: str, reason: str) -> str:
    """'s_max unidentified: no plateau ...' (the reason's own leading 's_max: ' dropped)."""
    return f"{name} unidentified: {reason.removeprefix(f'{name}: ')}"


def unidentified(record: dict[str, Any]) -> dict[str, str]:
    """Parameter -> reason for each parameter of a fit record that is unidentified."""
    return {name: entry.get("reason") or "no value"
            for name, entry in record["parameters"].items()
            if entry["value"] is None or not math.isfinite(entry["value"])}
