"""CSV files of the accuracy study read back with their types (written by ``biaxial.report.tables``)."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from biaxial.errors import InputFileError


def _typed(text: str) -> Any:
    if text == "":
        return math.nan
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


TEXT_COLUMNS = frozenset({"cause", "point", "reference", "label", "knob", "method", "quantity",
                          "status", "how", "system", "damping", "kind", "where", "target",
                          "goal"})


def read_rows(path: str | Path, required: Sequence[str] = ()) -> list[dict[str, Any]]:
    """Rows of a CSV written by ``biaxial.report.tables.write_csv`` or ``write_table`` (numbers,
    booleans and NaN restored), except the text columns (TEXT_COLUMNS: ids, names, causes)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputFileError(f"table {str(path)!r} cannot be read: {exc.strerror}") from None
    reader = csv.DictReader(io.StringIO(text))
    missing = [c for c in required if c not in (reader.fieldnames or [])]
    if missing:
        raise InputFileError(f"table {str(path)!r} lacks the column {missing[0]!r}")
    return [{k: (v if k in TEXT_COLUMNS else _typed(v)) for k, v in row.items()} for row in reader]
