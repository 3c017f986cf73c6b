"""The experiment database: ``results/experiments.sqlite``, rebuilt from the result files.

The run, ensemble and fit files stay the source of truth; the database is an index over them,
rebuilt whole by the workflow's ``database`` rule (one writer; written to a temporary file,
then renamed, so readers never see a half-built database). The manifest (``studies.yaml``)
says which points each study holds, under which names, and with which seed set. Tables:

- ``studies``   (study, point_id, name, seed_set): which points each study holds, the point's
  readable name in the study (``results/studies/<study>/<name>``) and the study's seed set.
- ``seed_sets`` (seed_set, n_seeds, seeds JSON): every seed set of the manifest
  (``seeds-1-100`` for seeds 1..100, a hash label for other lists).
- ``points``    (point_id, packing_id, parameters JSON, path, one column per parameter by its
  dotted name, e.g. ``"shear.strain"`` - quote dotted names in SQL); ``packing_id`` names the
  shared packings ``packings/<packing_id>/``.
- ``runs``      (run_id, study, seed_set, point_id, protocol, seed, status, parameters,
  loading, prepare_method, n_particles, n_steps, wall_seconds, ns_per_particle_step,
  peak_inertial_number, max_kinetic_to_elastic, quasi_static_warning, path, biaxial_version,
  numba_version, created, failure): one row per expected run (the study's seeds; the fitted
  protocols, the config's paths and the study's own ``protocols``, e.g. ``moduli``) and study it belongs
  to; status ``ok`` (file present), ``failed`` (a failure record: ``failure`` says which
  stage failed, its exit code and message), ``missing`` (not yet made) or ``unreadable``;
  ``loading`` and ``prepare_method`` from the run's attributes ``loading`` and
  ``prepare.method`` (``dynamic`` and ``walls`` for files that predate them);
  ``quasi_static_warning`` is the run's own (empty when quasi-static).
- ``packings``  (packing_id, seed, status, prepare_method, n_particles, n_steps, time,
  wall_seconds, ns_per_particle_step, pressure, tau, coordination, coordination_nonrattler,
  rattler_fraction, area_fraction, path, biaxial_version, created, failure): one row per
  packing (status ``ok``, ``failed`` with its ``failure``, ``missing`` or ``unreadable``) the
  studies' points start from (``packings/<packing_id>/seed<k>.nc``), with what the
  preparation reached: pressure and tau (N/m), the coordination with and without rattlers,
  the rattler fraction and the area fraction pi sum r^2 / (Lx Ly); ``n_steps`` and ``time``
  (simulated s) are the preparation's steps (force evaluations of the minimising one, time 0).
- ``ensembles`` (study, seed_set, point_id, protocol, n_realizations, n_samples, path).
- ``fits``      (study, seed_set, point_id, parameter, value, ci_low, ci_high, spread, unit,
  n_realizations, method, reason, path): one row per fitted model parameter (``B``, ``G``,
  ``s_max``, ``A0``, ``A_max``, ``beta_A``, ``A_max_over_2B``) and, where the study runs
  ``moduli``, per entry of the linear response (``B_linear_response``, ``G_linear_response``,
  ``A0_linear_response``, ``A0_over_2B_linear_response``, ``method`` ``linear_response``);
  the names differ, so the key (study, point_id, parameter) holds both B's, and
  ``parameter = 'B'`` is the dynamic fit's as before; NaN is stored as NULL. A
  parameter the fit could not identify (``"value": null`` in fit.json) has a NULL value and
  interval and the fit's ``reason``; ``reason`` is NULL for the others.
- ``accuracy``  (knob, point, label, value, method, n_particles, I_shear, dt_fraction,
  strain_step, force_tol, shear_strain, quantity, deviation, ci_low, ci_high, total, target,
  meets_target, cost, cpu_to_target, ...): the accuracy study's results, one row per knob
  setting (a point and its method: dynamic or quasi-static ramps, or the linear response)
  and fitted quantity (``biaxial.accuracy.presentation``), from ``accuracy/accuracy.csv``
  beside the manifest when the accuracy study has run; empty otherwise.

A point that belongs to two studies appears once per study in ``runs``, ``ensembles`` and
``fits`` (filter with ``study = ...``); its files exist once per seed set.
"""

from __future__ import annotations

import datetime as dt
import json
import math
import sqlite3
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from biaxial import params
from biaxial.errors import InputFileError, ParameterError
from biaxial.failures import STATUS_FAILED, record_of_attrs
from biaxial.files import (
    decode_attrs,
    file_parameters,
    read_packing_file,
    read_yaml_mapping,
)
from biaxial.vocabulary import layout

DEFAULT_PATH = Path("results") / layout.DATABASE

RUN_COLUMNS = (
    "run_id", "study", "seed_set", "point_id", "protocol", "seed", "status", "parameters",
    "loading", "prepare_method", "n_particles", "n_steps", "wall_seconds",
    "ns_per_particle_step", "peak_inertial_number", "max_kinetic_to_elastic",
    "quasi_static_warning", "path", "biaxial_version", "numba_version", "created", "failure",
)
PACKING_COLUMNS = (
    "packing_id", "seed", "status", "prepare_method", "n_particles", "n_steps", "time",
    "wall_seconds", "ns_per_particle_step", "pressure", "tau", "coordination",
    "coordination_nonrattler", "rattler_fraction", "area_fraction", "path", "biaxial_version",
    "created", "failure",
)
FIT_COLUMNS = (
    "study", "seed_set", "point_id", "parameter", "value", "ci_low", "ci_high", "spread",
    "unit", "n_realizations", "method", "reason", "path",
)
# What a run file that predates an attribute was made with.
RUN_METHOD_DEFAULTS = {"loading": "dynamic", "prepare.method": "walls"}

SCHEMA = """
CREATE TABLE studies (study TEXT NOT NULL, point_id TEXT NOT NULL, name TEXT NOT NULL,
    seed_set TEXT NOT NULL, PRIMARY KEY (study, point_id));
CREATE TABLE seed_sets (seed_set TEXT PRIMARY KEY, n_seeds INTEGER NOT NULL, seeds TEXT NOT NULL);
CREATE TABLE runs (
    run_id TEXT NOT NULL, study TEXT NOT NULL, seed_set TEXT NOT NULL, point_id TEXT NOT NULL,
    protocol TEXT NOT NULL, seed INTEGER NOT NULL, status TEXT NOT NULL, parameters TEXT,
    loading TEXT, prepare_method TEXT, n_particles INTEGER, n_steps INTEGER,
    wall_seconds REAL, ns_per_particle_step REAL, peak_inertial_number REAL,
    max_kinetic_to_elastic REAL, quasi_static_warning TEXT, path TEXT NOT NULL,
    biaxial_version TEXT, numba_version TEXT, created TEXT, failure TEXT,
    PRIMARY KEY (study, run_id));
CREATE TABLE packings (
    packing_id TEXT NOT NULL, seed INTEGER NOT NULL, status TEXT NOT NULL, prepare_method TEXT,
    n_particles INTEGER, n_steps INTEGER, time REAL, wall_seconds REAL,
    ns_per_particle_step REAL, pressure REAL, tau REAL, coordination REAL,
    coordination_nonrattler REAL, rattler_fraction REAL, area_fraction REAL,
    path TEXT NOT NULL, biaxial_version TEXT, created TEXT, failure TEXT,
    PRIMARY KEY (packing_id, seed));
CREATE TABLE ensembles (
    study TEXT NOT NULL, seed_set TEXT NOT NULL, point_id TEXT NOT NULL, protocol TEXT NOT NULL,
    n_realizations INTEGER, n_samples INTEGER, path TEXT NOT NULL,
    PRIMARY KEY (study, point_id, protocol));
CREATE TABLE fits (
    study TEXT NOT NULL, seed_set TEXT NOT NULL, point_id TEXT NOT NULL,
    parameter TEXT NOT NULL, value REAL, ci_low REAL, ci_high REAL, spread REAL, unit TEXT,
    n_realizations INTEGER, method TEXT, reason TEXT, path TEXT NOT NULL,
    PRIMARY KEY (study, point_id, parameter));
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
        attrs = decode_attrs(attrs)
        attrs["_n_samples"] = len(nc.dimensions["sample"]) if "sample" in nc.dimensions else None
    return attrs


def read_manifest(path: str | Path) -> dict[str, Any]:
    """The workflow's ``studies.yaml``: ``protocols`` (of every study), ``seed_sets`` (label ->
    seeds) and ``studies`` (name -> ``seed_set``, ``points``, readable name -> point id, and
    optionally its own ``protocols``)."""
    manifest = read_yaml_mapping(path, "study manifest", ("protocols", "seed_sets", "studies"))
    for study, entry in manifest["studies"].items():
        if not isinstance(entry, dict) or not {"seed_set", "points"} <= set(entry):
            raise InputFileError(
                f"study manifest {str(path)!r}: study {study!r} needs 'seed_set' and 'points'")
        if entry["seed_set"] not in manifest["seed_sets"]:
            raise InputFileError(f"study manifest {str(path)!r}: study {study!r}: seed set "
                                 f"{entry['seed_set']!r} is not in 'seed_sets'")
    return manifest


def _failure_columns(row: dict[str, Any], attrs: dict[str, Any]) -> None:
    """``status`` ok, or failed with the ``failure`` of a failure record's attributes."""
    failure = record_of_attrs(attrs)
    row["status"] = "ok" if failure is None else STATUS_FAILED
    row["failure"] = None if failure is None else failure.cause()


def _run_row(study: str, seed_set: str, point: str, protocol: str, seed: int,
             path: Path) -> tuple:
    row: dict[str, Any] = dict.fromkeys(RUN_COLUMNS)
    row.update(run_id=f"{point}/{protocol}/seed{seed}", study=study, seed_set=seed_set,
               point_id=point, protocol=protocol, seed=seed, path=str(path), status="missing")
    if path.is_file():
        try:
            attrs = _netcdf_attrs(path)
        except (OSError, InputFileError):
            row["status"] = "unreadable"
        else:
            _failure_columns(row, attrs)
            run_params = file_parameters(attrs)
            row.update(
                parameters=json.dumps(run_params, sort_keys=True),
                loading=attrs.get("loading", RUN_METHOD_DEFAULTS["loading"]),
                prepare_method=attrs.get("prepare.method", RUN_METHOD_DEFAULTS["prepare.method"]),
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


def _packing_row(packing: str, seed: int, path: Path) -> tuple:
    """A packing file's row, from one reading of the file: a failure record's cause, or the
    packing's attributes and area fraction."""
    row: dict[str, Any] = dict.fromkeys(PACKING_COLUMNS)
    row.update(packing_id=packing, seed=seed, path=str(path), status="missing")
    if not path.is_file():
        return tuple(row[c] for c in PACKING_COLUMNS)
    try:
        packing_file = read_packing_file(path)
        arrays, attrs = packing_file.arrays, packing_file.attrs
    except InputFileError:
        arrays, attrs = {}, {}
    failure = record_of_attrs(attrs)
    if failure is not None:
        row.update(status=STATUS_FAILED, failure=failure.cause(), created=_created(path))
    elif "r" not in arrays or "Lx" not in attrs or "Ly" not in attrs:
        row["status"] = "unreadable"
    else:
        row.update(
            {key: _plain(attrs.get(key)) for key in PACKING_COLUMNS if key in attrs},
            status="ok", packing_id=packing, seed=seed,
            prepare_method=attrs.get("prepare.method", RUN_METHOD_DEFAULTS["prepare.method"]),
            area_fraction=float(math.pi * np.sum(arrays["r"]**2) / (attrs["Lx"] * attrs["Ly"])),
            created=_created(path),
        )
    return tuple(row[c] for c in PACKING_COLUMNS)


def _fit_rows(study: str, seed_set: str, point: str, path: Path) -> list[tuple]:
    """One row per entry of the fit record (``fit.record.entries``: the fitted parameters
    and the ``<name>_linear_response`` ones)."""
    from biaxial.fit.record import entries

    try:
        fit = json.loads(path.read_text())
        named = entries(fit)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise InputFileError(f"fit file {str(path)!r} is unreadable or malformed ({exc})") from None
    rows = []
    for name, entry in named.items():
        value = entry.get("value")
        rows.append((
            study, seed_set, point, name, value, entry.get("ci_low"), entry.get("ci_high"),
            entry.get("spread"), entry.get("unit"), fit.get("n_realizations"),
            entry.get("method"), entry.get("reason") if value is None else None, str(path),
        ))
    return rows


def _point_parameters(root: Path, point: str) -> dict[str, Any] | None:
    path = root / layout.PARAMS_FILE.format(point=point)
    if not path.is_file():
        return None
    return params.validate(params.read_config(path))


def build(manifest_path: str | Path, out: str | Path) -> dict[str, int]:
    """Rebuild the database at ``out`` from the files under the manifest's directory.

    The files are where :mod:`biaxial.vocabulary.layout` puts them under that directory: a
    point's ``params.yaml``, the packings, the runs (shared by every seed set) and, per seed
    set, the ensembles and ``fit.json``. Returns the number of rows of each table.
    """
    from biaxial.accuracy import presentation as accuracy_table
    from biaxial.files import atomic_path
    from biaxial.params.points import preparation_id

    manifest_path = Path(manifest_path)
    manifest = read_manifest(manifest_path)
    root = manifest_path.parent
    keys = list(params.defaults())
    studies = manifest["studies"]

    def insert(con: sqlite3.Connection, table: str, rows: Iterable[Sequence[Any]]) -> None:
        rows = list(rows)
        if rows:
            marks = ", ".join("?" * len(rows[0]))
            con.executemany(f"INSERT INTO {table} VALUES ({marks})", rows)

    with atomic_path(out) as tmp:
        con = sqlite3.connect(tmp)
        try:
            con.executescript(SCHEMA)
            columns = ", ".join(f'"{key}"' for key in keys)
            con.execute(f"CREATE TABLE points (point_id TEXT PRIMARY KEY, packing_id TEXT, "
                        f"parameters TEXT, path TEXT, {columns})")
            insert(con, "seed_sets", [(label, len(seeds), json.dumps([int(s) for s in seeds]))
                                      for label, seeds in manifest["seed_sets"].items()])
            packing_seeds: dict[str, set[int]] = {}
            point_packing: dict[str, str | None] = {}
            for point in sorted({p for entry in studies.values() for p in entry["points"].values()}):
                values = _point_parameters(root, point)
                point_packing[point] = preparation_id(values) if values else None
                row = [point, point_packing[point],
                       json.dumps(values, sort_keys=True) if values else None,
                       str(root / Path(layout.PARAMS_FILE.format(point=point)).parent)]
                row += [values[key] if values else None for key in keys]
                insert(con, "points", [row])
            for study, entry in studies.items():
                seed_set = entry["seed_set"]
                seeds = manifest["seed_sets"][seed_set]
                protocols = [*manifest["protocols"], *entry.get("protocols", [])]
                for name, point in entry["points"].items():
                    if point_packing[point] is not None:
                        packing_seeds.setdefault(point_packing[point], set()).update(seeds)
                    insert(con, "studies", [(study, point, name, seed_set)])
                    insert(con, "runs", [
                        _run_row(study, seed_set, point, protocol, seed, root / layout.RUN.format(
                            point=point, protocol=protocol, seed=seed))
                        for protocol in protocols for seed in seeds])
                    for protocol in protocols:
                        ensemble = root / layout.ENSEMBLE.format(point=point, seedset=seed_set,
                                                                 protocol=protocol)
                        if ensemble.is_file():
                            attrs = _netcdf_attrs(ensemble)
                            insert(con, "ensembles", [(
                                study, seed_set, point, protocol, attrs.get("n_realizations"),
                                attrs["_n_samples"], str(ensemble))])
                    fit = root / layout.FIT.format(point=point, seedset=seed_set)
                    if fit.is_file():
                        insert(con, "fits", _fit_rows(study, seed_set, point, fit))
            insert(con, "packings", [
                _packing_row(packing, int(seed), root / layout.PACKING.format(prep=packing, seed=seed))
                for packing in sorted(packing_seeds) for seed in sorted(packing_seeds[packing])])
            con.execute(accuracy_table.DATABASE_CREATE)
            insert(con, "accuracy", accuracy_table.database_rows(root / layout.ACCURACY)[1])
            con.commit()
            counts = {table: con.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]
                      for table in ("studies", "seed_sets", "points", "packings", "runs",
                                    "ensembles", "fits", "accuracy")}
        finally:
            con.close()
    return counts


# --- queries --------------------------------------------------------------------------------


# What a read-only query may do (the authorizer's action codes): select and read, call
# functions but load_extension, recurse in a WITH, and read the schema table (SQLite reports
# the table-valued pragmas such as pragma_table_info('runs') as an update of it).
READ_ACTIONS = frozenset({sqlite3.SQLITE_SELECT, sqlite3.SQLITE_READ, sqlite3.SQLITE_RECURSIVE})
# Pragmas that inspect the schema, whatever their argument (a table or index name); any
# other pragma only without an argument (reading its setting) and if it does not act.
INSPECTING_PRAGMAS = frozenset({
    "table_info", "table_xinfo", "table_list", "index_list", "index_info", "index_xinfo",
    "foreign_key_list", "foreign_key_check", "integrity_check", "quick_check", "collation_list",
    "function_list", "module_list", "pragma_list", "compile_options", "database_list"})
ACTING_PRAGMAS = frozenset({"optimize", "shrink_memory", "incremental_vacuum", "wal_checkpoint"})
_ACTIONS = {getattr(sqlite3, name): name.removeprefix("SQLITE_").replace("_", " ") for name in (
    "SQLITE_ATTACH", "SQLITE_DETACH", "SQLITE_INSERT", "SQLITE_UPDATE", "SQLITE_DELETE",
    "SQLITE_CREATE_TABLE", "SQLITE_CREATE_TEMP_TABLE", "SQLITE_CREATE_INDEX",
    "SQLITE_CREATE_TEMP_INDEX", "SQLITE_CREATE_VIEW", "SQLITE_CREATE_TEMP_VIEW",
    "SQLITE_CREATE_TRIGGER", "SQLITE_CREATE_TEMP_TRIGGER", "SQLITE_CREATE_VTABLE",
    "SQLITE_DROP_TABLE", "SQLITE_DROP_TEMP_TABLE", "SQLITE_DROP_INDEX", "SQLITE_DROP_TEMP_INDEX",
    "SQLITE_DROP_VIEW", "SQLITE_DROP_TEMP_VIEW", "SQLITE_DROP_TRIGGER", "SQLITE_DROP_TEMP_TRIGGER",
    "SQLITE_DROP_VTABLE", "SQLITE_ALTER_TABLE", "SQLITE_REINDEX", "SQLITE_ANALYZE",
    "SQLITE_TRANSACTION", "SQLITE_SAVEPOINT", "SQLITE_PRAGMA", "SQLITE_FUNCTION")}
SCHEMA_TABLES = ("sqlite_master", "sqlite_schema")


def _read_action(action: int, arg1: str | None, arg2: str | None) -> bool:
    """Whether an authorizer request (action code and its two arguments) is a read."""
    if action in READ_ACTIONS:
        return True
    if action == sqlite3.SQLITE_FUNCTION:
        return arg2 != "load_extension"
    if action == sqlite3.SQLITE_PRAGMA:
        return arg1 in INSPECTING_PRAGMAS or (arg2 is None and arg1 not in ACTING_PRAGMAS)
    return action == sqlite3.SQLITE_UPDATE and arg1 in SCHEMA_TABLES


def _refused_text(action: int, arg1: str | None, arg2: str | None) -> str:
    """An action the authorizer refused, as the statement's words: 'ATTACH 'x.db'', 'PRAGMA
    user_version = 3', 'INSERT runs', 'function load_extension', 'a change of the schema'."""
    if action == sqlite3.SQLITE_FUNCTION:
        return f"function {arg2}"
    if action == sqlite3.SQLITE_PRAGMA:
        return f"PRAGMA {arg1}" + (f" = {arg2}" if arg2 is not None else "")
    if arg1 in (*SCHEMA_TABLES, "sqlite_temp_master"):  # asked first by CREATE, DROP, ALTER
        return "a change of the schema (CREATE, DROP or ALTER)"
    if action == sqlite3.SQLITE_ATTACH:  # VACUUM attaches a new database, VACUUM INTO a file
        return f"ATTACH (or VACUUM INTO) {arg1!r}" if arg1 else "VACUUM"
    return " ".join(filter(None, [_ACTIONS.get(action, f"action {action}"), arg1]))


def connect_readonly(path: str | Path) -> tuple[sqlite3.Connection, list[str]]:
    """A connection that only reads: the file opened read-only (``mode=ro``), and an
    authorizer (``set_authorizer``) that lets reads pass (:func:`_read_action`) and refuses
    everything else before it runs: writes of any kind, ATTACH and DETACH, VACUUM and
    VACUUM INTO, pragmas that set a value, ``load_extension``, transactions. Returns the
    connection and the list the authorizer appends each refused action to (code and
    arguments)."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"database {str(path)!r} does not exist (run the workflow's database rule)")
    con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    refused: list[tuple[int, str | None, str | None]] = []

    def authorize(action: int, arg1: str | None, arg2: str | None, database: str | None,
                  source: str | None) -> int:
        if _read_action(action, arg1, arg2):
            return sqlite3.SQLITE_OK
        refused.append((action, arg1, arg2))
        return sqlite3.SQLITE_DENY

    con.set_authorizer(authorize)
    return con, refused


def query(path: str | Path, sql: str, args: Sequence[Any] = ()) -> tuple[list[str], list[tuple]]:
    """Run one SQL statement on a connection that only reads (:func:`connect_readonly`);
    returns (column names, rows). InputFileError in one line for a statement that is not a
    read (naming what it would do) or that SQLite refuses."""
    con, refused = connect_readonly(path)
    try:
        cursor = con.execute(sql, tuple(args))
        rows = cursor.fetchall()
        names = [d[0] for d in cursor.description or ()]
    except sqlite3.Error as exc:
        if refused:
            raise InputFileError(f"query refused: the database is opened for reading only, and "
                                 f"{_refused_text(*refused[0])} is not a read") from None
        raise InputFileError(f"query failed: {' '.join(str(exc).split())}") from None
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
