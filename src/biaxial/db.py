"""The experiment database: ``results/experiments.sqlite``, rebuilt from the result files.

The run, ensemble and fit files stay the source of truth; the database is an index over them,
rebuilt whole by the workflow's ``database`` rule (one writer; written to a temporary file,
then renamed, so readers never see a half-built database). Tables:

- ``studies``   (study, point_id): which points each study holds.
- ``points``    (point_id, parameters JSON, path, one column per parameter by its dotted name,
  e.g. ``"shear.strain"`` - quote dotted names in SQL).
- ``runs``      (run_id, study, point_id, protocol, seed, status, parameters, n_particles,
  n_steps, wall_seconds, ns_per_particle_step, peak_inertial_number, max_kinetic_to_elastic,
  quasi_static_warning, path, biaxial_version, numba_version, created): one row per expected
  run and study it belongs to; status ``ok`` (file present), ``missing`` (not yet made) or
  ``unreadable``; ``quasi_static_warning`` is the run's own (empty when quasi-static).
- ``ensembles`` (study, point_id, protocol, n_realizations, n_samples, path).
- ``fits``      (study, point_id, parameter, value, ci_low, ci_high, spread, unit,
  n_realizations, method, path): one row per fitted model parameter (``B``, ``G``, ``s_max``,
  ``A0``, ``A_max``, ``beta_A``, ``A_max_over_2B``); NaN is stored as NULL.

A point that belongs to two studies appears once per study in ``runs``, ``ensembles`` and
``fits`` (filter with ``study = ...``); its files exist once.
"""

from __future__ import annotations

import datetime as dt
import json
import sqlite3
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from biaxial import params
from biaxial.errors import InputFileError, ParameterError
from biaxial.files import read_yaml_mapping

DEFAULT_PATH = Path("results/experiments.sqlite")

RUN_COLUMNS = (
    "run_id", "study", "point_id", "protocol", "seed", "status", "parameters", "n_particles",
    "n_steps", "wall_seconds", "ns_per_particle_step", "peak_inertial_number",
    "max_kinetic_to_elastic", "quasi_static_warning", "path", "biaxial_version",
    "numba_version", "created",
)
ENSEMBLE_COLUMNS = ("study", "point_id", "protocol", "n_realizations", "n_samples", "path")
FIT_COLUMNS = (
    "study", "point_id", "parameter", "value", "ci_low", "ci_high", "spread", "unit",
    "n_realizations", "method", "path",
)

SCHEMA = """
CREATE TABLE studies (study TEXT NOT NULL, point_id TEXT NOT NULL, PRIMARY KEY (study, point_id));
CREATE TABLE runs (
    run_id TEXT NOT NULL, study TEXT NOT NULL, point_id TEXT NOT NULL, protocol TEXT NOT NULL,
    seed INTEGER NOT NULL, status TEXT NOT NULL, parameters TEXT, n_particles INTEGER,
    n_steps INTEGER, wall_seconds REAL, ns_per_particle_step REAL, peak_inertial_number REAL,
    max_kinetic_to_elastic REAL, quasi_static_warning TEXT, path TEXT NOT NULL,
    biaxial_version TEXT, numba_version TEXT, created TEXT, PRIMARY KEY (study, run_id));
CREATE TABLE ensembles (
    study TEXT NOT NULL, point_id TEXT NOT NULL, protocol TEXT NOT NULL, n_realizations INTEGER,
    n_samples INTEGER, path TEXT NOT NULL, PRIMARY KEY (study, point_id, protocol));
CREATE TABLE fits (
    study TEXT NOT NULL, point_id TEXT NOT NULL, parameter TEXT NOT NULL, value REAL,
    ci_low REAL, ci_high REAL, spread REAL, unit TEXT, n_realizations INTEGER, method TEXT,
    path TEXT NOT NULL, PRIMARY KEY (study, point_id, parameter));
"""


def _plain(value: Any) -> Any:
    """numpy scalars and arrays from netCDF attributes as plain Python values."""
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def _created(path: Path) -> str:
    stamp = dt.datetime.fromtimestamp(path.stat().st_mtime, tz=dt.timezone.utc)
    return stamp.isoformat(timespec="seconds")


def _netcdf_attrs(path: Path) -> dict[str, Any]:
    import netCDF4

    with netCDF4.Dataset(path) as nc:
        attrs = {name: _plain(nc.getncattr(name)) for name in nc.ncattrs()}
        attrs["_n_samples"] = len(nc.dimensions["sample"]) if "sample" in nc.dimensions else None
    return attrs


def read_manifest(path: str | Path) -> dict[str, Any]:
    """The workflow's ``studies.yaml``: ``seeds``, ``protocols`` and ``studies`` (name -> ids)."""
    return read_yaml_mapping(path, "study manifest", ("seeds", "protocols", "studies"))


def _run_row(study: str, point: str, protocol: str, seed: int, path: Path) -> tuple:
    row: dict[str, Any] = dict.fromkeys(RUN_COLUMNS)
    row.update(run_id=f"{point}/{protocol}/seed{seed}", study=study, point_id=point,
               protocol=protocol, seed=seed, path=str(path), status="missing")
    if path.is_file():
        try:
            attrs = _netcdf_attrs(path)
        except OSError:
            row["status"] = "unreadable"
        else:
            run_params = {key: attrs[key] for key in params.defaults() if key in attrs}
            row.update(
                status="ok", parameters=json.dumps(run_params, sort_keys=True),
                n_particles=attrs.get("n_particles"), n_steps=attrs.get("n_steps"),
                wall_seconds=attrs.get("wall_seconds"),
                ns_per_particle_step=attrs.get("ns_per_particle_step"),
                peak_inertial_number=attrs.get("peak_inertial_number"),
                max_kinetic_to_elastic=attrs.get("max_kinetic_to_elastic"),
                quasi_static_warning=attrs.get("quasi_static_warning"),
                biaxial_version=attrs.get("biaxial_version"),
                numba_version=attrs.get("numba_version"), created=_created(path),
            )
    return tuple(row[c] for c in RUN_COLUMNS)


def _fit_rows(study: str, point: str, path: Path) -> list[tuple]:
    try:
        fit = json.loads(path.read_text())
        fitted = fit["parameters"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputFileError(f"fit file {str(path)!r} is unreadable or malformed ({exc})") from None
    rows = []
    for name, entry in fitted.items():
        rows.append((
            study, point, name, entry.get("value"), entry.get("ci_low"), entry.get("ci_high"),
            entry.get("spread"), entry.get("unit"), fit.get("n_realizations"),
            entry.get("method"), str(path),
        ))
    return rows


def _point_parameters(point_dir: Path) -> dict[str, Any] | None:
    path = point_dir / "params.yaml"
    if not path.is_file():
        return None
    return params.validate(params.read_config(path))


def build(manifest_path: str | Path, out: str | Path) -> dict[str, int]:
    """Rebuild the database at ``out`` from the files under the manifest's directory.

    Returns the number of rows of each table.
    """
    from biaxial.files import atomic_path

    manifest_path = Path(manifest_path)
    manifest = read_manifest(manifest_path)
    root = manifest_path.parent
    keys = list(params.defaults())
    with atomic_path(out) as tmp:
        con = sqlite3.connect(tmp)
        try:
            con.executescript(SCHEMA)
            columns = ", ".join(f'"{key}"' for key in keys)
            con.execute(
                f"CREATE TABLE points (point_id TEXT PRIMARY KEY, parameters TEXT, path TEXT, {columns})"
            )
            for point in sorted({p for ids in manifest["studies"].values() for p in ids}):
                point_dir = root / "points" / point
                values = _point_parameters(point_dir)
                row = [point, json.dumps(values, sort_keys=True) if values else None, str(point_dir)]
                row += [values[key] if values else None for key in keys]
                con.execute(f"INSERT INTO points VALUES ({', '.join('?' * len(row))})", row)
            for study, ids in manifest["studies"].items():
                for point in ids:
                    point_dir = root / "points" / point
                    con.execute("INSERT INTO studies VALUES (?, ?)", (study, point))
                    for protocol in manifest["protocols"]:
                        for seed in manifest["seeds"]:
                            path = point_dir / "runs" / protocol / f"seed{seed}.nc"
                            con.execute(f"INSERT INTO runs VALUES ({', '.join('?' * len(RUN_COLUMNS))})",
                                        _run_row(study, point, protocol, seed, path))
                        ensemble = point_dir / f"ensemble_{protocol}.nc"
                        if ensemble.is_file():
                            attrs = _netcdf_attrs(ensemble)
                            con.execute("INSERT INTO ensembles VALUES (?, ?, ?, ?, ?, ?)", (
                                study, point, protocol, attrs.get("n_realizations"),
                                attrs["_n_samples"], str(ensemble)))
                    fit = point_dir / "fit.json"
                    if fit.is_file():
                        con.executemany(
                            f"INSERT INTO fits VALUES ({', '.join('?' * len(FIT_COLUMNS))})",
                            _fit_rows(study, point, fit))
            con.commit()
            counts = {table: con.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]
                      for table in ("studies", "points", "runs", "ensembles", "fits")}
        finally:
            con.close()
    return counts


# --- queries --------------------------------------------------------------------------------


def connect_readonly(path: str | Path) -> sqlite3.Connection:
    """A read-only connection (``mode=ro``): queries can never change the database."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"database {str(path)!r} does not exist (run the workflow's database rule)")
    return sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)


def query(path: str | Path, sql: str, args: Sequence[Any] = ()) -> tuple[list[str], list[tuple]]:
    """Run one SQL statement on a read-only connection; returns (column names, rows)."""
    con = connect_readonly(path)
    try:
        cursor = con.execute(sql, tuple(args))
        rows = cursor.fetchall()
        names = [d[0] for d in cursor.description or ()]
    except sqlite3.Error as exc:
        raise InputFileError(f"query failed: {exc}") from None
    finally:
        con.close()
    return names, rows


def filters(study: str | None, where: Iterable[str], columns: Sequence[str]) -> tuple[str, list[Any]]:
    """SQL ``WHERE`` clause for ``--study`` and ``--where KEY=VALUE`` filters.

    KEY is a column of the table or a run parameter (matched through the ``points`` table).
    VALUE is parsed as YAML, so ``k=5000`` matches 5000.0.
    """
    clauses: list[str] = []
    values: list[Any] = []
    if study is not None:
        clauses.append("study = ?")
        values.append(study)
    for item in where:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"--where expects KEY=VALUE, got {item!r}")
        value = params.parse_value(text.strip())
        if key in columns:
            clauses.append(f'"{key}" = ?')
        elif key in params.defaults():
            clauses.append(f'point_id IN (SELECT point_id FROM points WHERE "{key}" = ?)')
        else:
            raise ParameterError(f"--where: {key!r} is neither a column nor a parameter")
        values.append(value)
    return (" WHERE " + " AND ".join(clauses)) if clauses else "", values
