"""The experiment database (biaxial.db, `biaxial db`), built from synthetic result files."""

import json
import sqlite3

import pandas as pd
import pytest
import yaml

from biaxial import db, ensemble, points
from biaxial.cli import main as cli_main
from biaxial.errors import InputFileError, ParameterError
from runfiles import write_run

FITTED = ("B", "G", "s_max", "A0", "A_max", "beta_A", "A_max_over_2B")


def make_results(root, seeds=(1, 2), missing=()):
    """results/ with studies 'base' (k=10000) and 'stiff' (k=10000 and k=5000)."""
    found, members = points.expand_studies({"n_particles": 50}, {"base": {}, "stiff": {"k": [10000.0, 5000.0]}})
    for pid, values in found.items():
        point_dir = root / "points" / pid
        point_dir.mkdir(parents=True)
        (point_dir / "params.yaml").write_text(yaml.safe_dump(values))
        for protocol in ("isotropic", "shear"):
            runs = [write_run(point_dir / "runs" / protocol / f"seed{s}.nc", s, protocol,
                              overrides=values, n_samples=values["n_samples"])
                    for s in seeds if (pid, protocol, s) not in missing]
            ensemble.gather(runs, point_dir / f"ensemble_{protocol}.nc")
        fit = {"n_realizations": len(seeds), "S0": 1.0, "settings": {},
               "parameters": {name: {"value": 1.5 if name != "A0" else None, "ci_low": 1.0,
                                     "ci_high": 2.0, "spread": 0.1, "unit": "N/m", "method": "test"}
                              for name in FITTED}}
        (point_dir / "fit.json").write_text(json.dumps(fit))
    manifest = root / "studies.yaml"
    manifest.write_text(yaml.safe_dump({"seeds": list(seeds), "protocols": ["isotropic", "shear"],
                                        "studies": members}))
    return manifest, members


@pytest.fixture
def database(tmp_path):
    manifest, members = make_results(tmp_path / "results")
    out = tmp_path / "results" / "experiments.sqlite"
    counts = db.build(manifest, out)
    return out, members, counts


def test_build_counts_rows_per_study(database):
    out, members, counts = database
    assert counts == {"studies": 3, "points": 2, "runs": 12, "ensembles": 6, "fits": 21}
    con = sqlite3.connect(out)
    assert con.execute("SELECT COUNT(*) FROM runs WHERE status = 'ok'").fetchone()[0] == 12
    row = con.execute("SELECT n_particles, n_steps, wall_seconds, ns_per_particle_step, seed FROM runs "
                      "WHERE study = 'base' AND protocol = 'shear' AND seed = 2").fetchone()
    assert row == (50, 1002, 1.0, 42.0, 2)
    stiff = members["stiff"][1]
    assert con.execute('SELECT k, "shear.strain" FROM points WHERE point_id = ?', (stiff,)).fetchone() == (5000.0, 0.1)
    assert con.execute("SELECT n_realizations, n_samples FROM ensembles LIMIT 1").fetchone() == (2, 201)
    assert con.execute("SELECT value FROM fits WHERE parameter = 'A0'").fetchone() == (None,)
    params_json = json.loads(con.execute("SELECT parameters FROM runs WHERE point_id = ?", (stiff,)).fetchone()[0])
    assert params_json["k"] == 5000.0


def test_missing_run_is_listed_as_missing(tmp_path):
    found, _ = points.expand_studies({"n_particles": 50}, {"base": {}})
    (pid,) = found
    manifest, _ = make_results(tmp_path, seeds=(1, 2, 3), missing={(pid, "shear", 3)})
    counts = db.build(manifest, tmp_path / "db.sqlite")
    assert counts["runs"] == 18
    names, rows = db.query(tmp_path / "db.sqlite", "SELECT study, run_id FROM runs WHERE status = 'missing'")
    assert sorted(rows) == [("base", f"{pid}/shear/seed3"), ("stiff", f"{pid}/shear/seed3")]


def test_cli_runs_filters_by_study_column_and_parameter(database, capsys):
    out, members, _ = database
    assert cli_main(["db", "runs", "--db", str(out), "--study", "stiff", "--where", "k=5000",
                     "--where", "protocol=shear", "--csv"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("study,point_id,protocol,seed,status")
    assert len(lines) == 3
    assert all(line.startswith(f"stiff,{members['stiff'][1]},shear,") for line in lines[1:])
    assert cli_main(["db", "runs", "--db", str(out), "--where", "nope=1"]) == 2
    assert "'nope'" in capsys.readouterr().err


def test_cli_fits_and_sql(database, capsys):
    out, _, _ = database
    assert cli_main(["db", "fits", "--db", str(out), "--study", "base"]) == 0
    table = capsys.readouterr().out.strip().splitlines()
    assert table[0].split()[:3] == ["study", "point_id", "parameter"]
    assert len(table) == 1 + len(FITTED)
    assert cli_main(["db", "sql", "--db", str(out), "SELECT COUNT(*) AS n FROM runs"]) == 0
    assert capsys.readouterr().out.split() == ["n", "12"]


def test_sql_connection_is_read_only(database, capsys):
    out, _, _ = database
    with pytest.raises(InputFileError, match="readonly"):
        db.query(out, "DELETE FROM runs")
    assert cli_main(["db", "sql", "--db", str(out), "DROP TABLE runs"]) == 2
    assert "readonly" in capsys.readouterr().err
    assert sqlite3.connect(out).execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 12


def test_pandas_read_sql_joins_fits_with_parameters(database):
    out, members, _ = database
    with sqlite3.connect(out) as con:
        frame = pd.read_sql("SELECT f.study, p.k, f.value FROM fits f JOIN points p USING (point_id) "
                            "WHERE f.parameter = 'B' ORDER BY f.study, p.k", con)
    assert frame.to_dict("list") == {"study": ["base", "stiff", "stiff"], "k": [10000.0, 5000.0, 10000.0],
                                     "value": [1.5, 1.5, 1.5]}


def test_missing_database_and_bad_where(tmp_path):
    with pytest.raises(InputFileError, match="does not exist"):
        db.query(tmp_path / "none.sqlite", "SELECT 1")
    with pytest.raises(ParameterError, match="KEY=VALUE"):
        db.filters(None, ["novalue"], db.RUN_COLUMNS)


def test_runs_carry_the_quasi_static_diagnostics(tmp_path):
    manifest, _ = make_results(tmp_path / "results", seeds=(1, 5))
    out = tmp_path / "experiments.sqlite"
    db.build(manifest, out)
    with sqlite3.connect(out) as con:
        flagged = con.execute(
            "SELECT DISTINCT seed FROM runs WHERE quasi_static_warning != ''").fetchall()
        inertial = dict(con.execute("SELECT seed, MAX(peak_inertial_number) FROM runs GROUP BY seed"))
    assert flagged == [(5,)]
    assert inertial == {1: pytest.approx(2e-4), 5: pytest.approx(1e-3)}
