"""The experiment database's ``accuracy`` table: one row per knob point and fitted quantity.

``rows(accuracy_dir)`` reads ``accuracy.csv`` of ``biaxial accuracy report`` and returns the
columns and row tuples (NaN and empty cells as None), ready for
``executemany(INSERT INTO accuracy ...)``; ``CREATE`` is the table's definition. No report yet:
no rows.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from biaxial.accuracy.report import ACCURACY_COLUMNS

TYPES = {"value": "REAL", "n_seeds": "INTEGER", "paired": "INTEGER", "deviation": "REAL",
         "ci_low": "REAL", "ci_high": "REAL", "width": "REAL", "width_wanted": "REAL",
         "interval_ok": "INTEGER", "seeds_needed": "REAL", "width_unpaired": "REAL",
         "total": "REAL", "total_low": "REAL", "total_high": "REAL", "target": "REAL",
         "meets_target": "INTEGER", "cost": "REAL", "is_reference": "INTEGER"}
CREATE = ("CREATE TABLE accuracy ("
          + ", ".join(f'"{c}" {TYPES.get(c, "TEXT")}' for c in ACCURACY_COLUMNS) + ")")


def _plain(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, bool):
        return int(value)
    return value


def rows(accuracy_dir: str | Path) -> tuple[list[str], list[tuple[Any, ...]]]:
    """(columns, rows) of the ``accuracy`` table from ``<accuracy_dir>/accuracy.csv``."""
    from biaxial.accuracy.tablefiles import read_rows

    path = Path(accuracy_dir) / "accuracy.csv"
    if not path.is_file():
        return list(ACCURACY_COLUMNS), []
    found = read_rows(path, ACCURACY_COLUMNS)
    return list(ACCURACY_COLUMNS), [tuple(_plain(r.get(c)) for c in ACCURACY_COLUMNS)
                                    for r in found]
