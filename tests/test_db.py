"""The experiment database (biaxial.db, `biaxial db`), built from synthetic result files."""

import json
import sqlite3

import pandas as pd
import pytest
import xarray as xr
import yaml

from biaxial import db, ensemble
from biaxial.cli import main as cli_main
from biaxial.errors import InputFileError, ParameterError
from biaxial.files import decode_attrs
from biaxial.params import points
from runfiles import write_run

FITTED = ("B", "G", "s_max", "A0", "A_max", "beta_A", "A_max_over_2B")


STUDIES = {"base": {}, "stiff": {"k": [10000.0, 5000.0]}}


def write_fit(path, n_realizations, value):
    """A fit.json whose A0 the fit could not identify (value null, with a reason)."""
    fit = {"n_realizations": n_realizations, "S0": 1.0, "settings": {},
           "parameters": {name: {"value": value, "ci_low": 1.0, "ci_high": 2.0, "spread": 0.1,
                                 "unit": "N/m", "method": "test", "reason": None}
                          for name in FITTED}}
    fit["parameters"]["A0"].update(value=None, ci_low=None, ci_high=None, spread=None,
                                   reason="A0: eq. 21 fit did not converge")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(fit))


def make_results(root, seeds=(1, 2), missing=(), studies=STUDIES):
    """results/ in the workflow's layout: by default studies 'base' (k=10000) and 'stiff'
    (k=10000 and k=5000); a study's own ``seeds`` gives it its own ensembles and fits."""
    found, members = points.expand_studies({"n_particles": 50}, studies)
    seed_sets = {name: points.study_seeds(study, list(seeds)) for name, study in studies.items()}
    labels = {name: points.seed_set_id(values) for name, values in seed_sets.items()}
    for pid, values in found.items():
        point_dir = root / "points" / pid
        point_dir.mkdir(parents=True)
        (point_dir / "params.yaml").write_text(yaml.safe_dump(values))
        for protocol in ("isotropic", "shear"):
            for s in sorted({s for name in studies for s in seed_sets[name] if pid in members[name]}):
                if (pid, protocol, s) not in missing:
                    write_run(point_dir / "runs" / protocol / f"seed{s}.nc", s, protocol,
                              overrides=values, n_samples=values["n_samples"])
        for name in studies:
            if pid not in members[name]:
                continue
            ensemble_dir = point_dir / labels[name]
            for protocol in ("isotropic", "shear"):
                runs = [point_dir / "runs" / protocol / f"seed{s}.nc" for s in seed_sets[name]
                        if (pid, protocol, s) not in missing]
                ensemble_dir.mkdir(exist_ok=True)
                ensemble.gather(runs, ensemble_dir / f"ensemble_{protocol}.nc")
            write_fit(ensemble_dir / "fit.json", len(seed_sets[name]), 1.5)
    names = {name: points.study_point_names({"n_particles": 50}, study, found, members[name])
             for name, study in studies.items()}
    manifest = root / "studies.yaml"
    manifest.write_text(yaml.safe_dump({
        "protocols": ["isotropic", "shear"],
        "seed_sets": {labels[name]: seed_sets[name] for name in studies},
        "studies": {name: {"seed_set": labels[name],
                           "points": {names[name][pid]: pid for pid in members[name]}}
                    for name in studies}}))
    return manifest, members


@pytest.fixture
def database(tmp_path):
    manifest, members = make_results(tmp_path / "results")
    out = tmp_path / "results" / "experiments.sqlite"
    counts = db.build(manifest, out)
    return out, members, counts


def test_build_counts_rows_per_study(database):
    out, members, counts = database
    assert counts == {"studies": 3, "seed_sets": 1, "points": 2, "packings": 4, "runs": 12,
                      "ensembles": 6, "fits": 21, "accuracy": 0}
    con = sqlite3.connect(out)
    assert con.execute("SELECT COUNT(*) FROM runs WHERE status = 'ok'").fetchone()[0] == 12
    row = con.execute("SELECT n_particles, n_steps, wall_seconds, ns_per_particle_step, seed FROM runs "
                      "WHERE study = 'base' AND protocol = 'shear' AND seed = 2").fetchone()
    assert row == (50, 1002, 1.0, 42.0, 2)
    stiff = members["stiff"][1]
    assert con.execute('SELECT k, "shear.strain" FROM points WHERE point_id = ?', (stiff,)).fetchone() == (5000.0, 0.1)
    assert con.execute("SELECT n_realizations, n_samples FROM ensembles LIMIT 1").fetchone() == (2, 201)
    assert con.execute("SELECT value FROM fits WHERE parameter = 'A0'").fetchone() == (None,)
    assert con.execute("SELECT name FROM studies WHERE point_id = ? AND study = 'stiff'",
                       (stiff,)).fetchone() == ("k=5000",)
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
    assert lines[0].startswith("study,seed_set,point_id,protocol,seed,status,loading")
    assert len(lines) == 3
    assert all(line.startswith(f"stiff,seeds-1-2,{members['stiff'][1]},shear,") for line in lines[1:])
    assert cli_main(["db", "runs", "--db", str(out), "--where", "nope=1"]) == 2
    assert "'nope'" in capsys.readouterr().err


def test_cli_fits_and_sql(database, capsys):
    out, _, _ = database
    assert cli_main(["db", "fits", "--db", str(out), "--study", "base"]) == 0
    table = capsys.readouterr().out.strip().splitlines()
    assert table[0].split()[:4] == ["study", "seed_set", "point_id", "parameter"]
    assert table[0].split()[-1] == "reason"
    assert len(table) == 1 + len(FITTED)
    assert cli_main(["db", "sql", "--db", str(out), "SELECT COUNT(*) AS n FROM runs"]) == 0
    assert capsys.readouterr().out.split() == ["n", "12"]


def test_sql_connection_is_read_only(database, capsys):
    out, _, _ = database
    with pytest.raises(InputFileError, match="reading only, and DELETE runs is not a read"):
        db.query(out, "DELETE FROM runs")
    assert cli_main(["db", "sql", "--db", str(out), "DROP TABLE runs"]) == 2
    assert "reading only, and a change of the schema (CREATE, DROP or ALTER) is not a read" in capsys.readouterr().err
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


def test_an_unidentified_parameter_is_null_with_its_reason(database):
    out, _, _ = database
    with sqlite3.connect(out) as con:
        rows = con.execute("SELECT DISTINCT value, ci_low, ci_high, spread, reason FROM fits "
                           "WHERE parameter = 'A0'").fetchall()
        identified = con.execute("SELECT DISTINCT value, ci_low, reason FROM fits "
                                 "WHERE parameter != 'A0'").fetchall()
    assert rows == [(None, None, None, None, "A0: eq. 21 fit did not converge")]
    assert identified == [(1.5, 1.0, None)]


def test_a_study_with_its_own_seeds_has_its_own_ensembles_and_fits(tmp_path):
    manifest, members = make_results(tmp_path / "results", seeds=(1, 2, 3),
                                     studies={"paper": {}, "explore": {"seeds": 2}})
    assert members["paper"] == members["explore"]
    out = tmp_path / "experiments.sqlite"
    counts = db.build(manifest, out)
    assert counts["seed_sets"] == 2 and counts["ensembles"] == 4 and counts["runs"] == 2 * (3 + 2)
    with sqlite3.connect(out) as con:
        ensembles = con.execute("SELECT study, seed_set, protocol, n_realizations, path FROM ensembles "
                                "ORDER BY study, protocol").fetchall()
        fits = dict(con.execute("SELECT seed_set, MAX(n_realizations) FROM fits GROUP BY seed_set"))
        seed_sets = dict(con.execute("SELECT seed_set, seeds FROM seed_sets"))
        runs = dict(con.execute("SELECT study, COUNT(*) FROM runs GROUP BY study"))
    assert [row[:4] for row in ensembles] == [
        ("explore", "seeds-1-2", "isotropic", 2), ("explore", "seeds-1-2", "shear", 2),
        ("paper", "seeds-1-3", "isotropic", 3), ("paper", "seeds-1-3", "shear", 3)]
    assert all(f"/{row[1]}/ensemble_" in row[4] for row in ensembles)
    assert fits == {"seeds-1-2": 2, "seeds-1-3": 3}
    assert {label: json.loads(text) for label, text in seed_sets.items()} == {
        "seeds-1-2": [1, 2], "seeds-1-3": [1, 2, 3]}
    assert runs == {"explore": 4, "paper": 6}


def test_runs_carry_loading_and_preparation_method(tmp_path):
    manifest, members = make_results(tmp_path / "results", studies={"base": {}})
    (pid,) = members["base"]
    old = tmp_path / "results" / "points" / pid / "runs" / "shear" / "seed1.nc"
    with xr.open_dataset(old) as ds:
        run = ds.load()
    run.attrs = decode_attrs(run.attrs)  # a file made before the `parameters` attribute and
    for key in ("loading", "prepare.method"):  # before these parameters existed
        del run.attrs[key]
    run.to_netcdf(old)
    with xr.open_dataset(old) as ds:
        assert "parameters" not in ds.attrs and "shear.duration" in ds.attrs
    quasistatic = tmp_path / "results" / "points" / pid / "runs" / "shear" / "seed2.nc"
    write_run(quasistatic, 2, "shear", overrides={"n_particles": 50, "loading": "quasistatic",
                                                  "prepare.method": "minimise"})
    out = tmp_path / "experiments.sqlite"
    db.build(manifest, out)
    with sqlite3.connect(out) as con:
        methods = con.execute("SELECT protocol, seed, loading, prepare_method FROM runs "
                              "ORDER BY protocol, seed").fetchall()
    assert methods == [("isotropic", 1, "dynamic", "walls"), ("isotropic", 2, "dynamic", "walls"),
                       ("shear", 1, "dynamic", "walls"), ("shear", 2, "quasistatic", "minimise")]


def test_malformed_manifest_names_the_study(tmp_path):
    manifest, _ = make_results(tmp_path / "results", studies={"base": {}})
    content = yaml.safe_load(manifest.read_text())
    content["studies"]["base"]["seed_set"] = "seeds-9-9"
    manifest.write_text(yaml.safe_dump(content))
    with pytest.raises(InputFileError, match="study 'base': seed set 'seeds-9-9'"):
        db.build(manifest, tmp_path / "db.sqlite")


def test_the_accuracy_study_results_answer_which_settings_meet_a_target(tmp_path):
    from biaxial.accuracy.presentation import ACCURACY_COLUMNS
    from biaxial.report.tables import write_csv

    manifest, _ = make_results(tmp_path / "results")
    settings = [("rate", 1e-3, 0.04, 0.05, 1), ("rate", 1e-2, 0.30, 0.05, 0), ("strain_step", 4e-4, 0.02, 0.05, 1)]
    rows = [{**{c: "" for c in ACCURACY_COLUMNS}, "knob": knob, "value": value, "quantity": "s_max",
             "total": total, "target": target, "meets_target": meets, "cost": 10.0 * value}
            for knob, value, total, target, meets in settings]
    write_csv(list(ACCURACY_COLUMNS), rows, tmp_path / "results" / "accuracy" / "accuracy.csv")
    out = tmp_path / "results" / "experiments.sqlite"
    assert db.build(manifest, out)["accuracy"] == 3
    con = sqlite3.connect(out)
    meeting = con.execute("SELECT knob, value FROM accuracy WHERE quantity = 's_max' AND meets_target = 1 "
                          "ORDER BY cost").fetchall()
    assert meeting == [("strain_step", 4e-4), ("rate", 1e-3)]
    assert con.execute("SELECT ci_low FROM accuracy LIMIT 1").fetchone() == (None,)


def test_the_accuracy_table_names_each_settings_method_size_and_joint_parameters(tmp_path):
    from biaxial.accuracy.presentation import ACCURACY_COLUMNS
    from biaxial.report.tables import write_csv

    manifest, _ = make_results(tmp_path / "results")
    nan = float("nan")
    settings = [  # knob, method, N, I, dt_fraction, strain step, force_tol, CPU to the target
        ("rate_dt", "dynamic", 1000, 1e-4, 0.1, nan, nan, 900.0),
        ("step_tol", "quasistatic", 1000, nan, nan, 8e-4, 1e-4, 400.0),
        ("linear_response", "linear_response", 16000, nan, nan, nan, nan, 300.0),
        ("n_particles", "dynamic", 16000, 4.9e-4, 0.02, nan, nan, nan)]
    rows = [{**{c: "" for c in ACCURACY_COLUMNS}, "knob": knob, "method": how, "n_particles": n,
             "I_shear": rate, "dt_fraction": dt, "strain_step": step, "force_tol": tol,
             "quantity": "2B", "cpu_to_target": cpu, "meets_target": int(cpu == cpu)}
            for knob, how, n, rate, dt, step, tol, cpu in settings]
    write_csv(list(ACCURACY_COLUMNS), rows, tmp_path / "results" / "accuracy" / "accuracy.csv")
    out = tmp_path / "results" / "experiments.sqlite"
    assert db.build(manifest, out)["accuracy"] == 4
    con = sqlite3.connect(out)
    cheapest = con.execute("SELECT method, n_particles FROM accuracy WHERE meets_target = 1 "
                           "ORDER BY cpu_to_target LIMIT 1").fetchone()
    assert cheapest == ("linear_response", 16000)
    joint = con.execute("SELECT I_shear, dt_fraction FROM accuracy WHERE knob = 'rate_dt'").fetchone()
    assert joint == (1e-4, 0.1)
    assert con.execute("SELECT strain_step, force_tol, I_shear FROM accuracy WHERE method = "
                       "'quasistatic'").fetchone() == (8e-4, 1e-4, None)
    types = {row[1]: row[2] for row in con.execute("PRAGMA table_info(accuracy)")}
    assert types["n_particles"] == "INTEGER" and types["cpu_to_target"] == "REAL"


def test_packings_table_holds_what_each_preparation_reached(tmp_path):
    import numpy as np

    from biaxial.dem.state import State, packing_dataset
    from biaxial.files import write_netcdf
    from biaxial.params.points import preparation_id

    root = tmp_path / "results"
    manifest, members = make_results(root, seeds=(1, 2, 3))
    point_values = {pid: yaml.safe_load((root / "points" / pid / "params.yaml").read_text())
                  for pid in members["stiff"]}
    prep = {pid: preparation_id(values) for pid, values in point_values.items()}
    base = members["base"][0]
    rng = np.random.default_rng(4)
    expected_area = {}
    for seed in (1, 2):  # seed 3 of the base packings is missing
        radii = rng.uniform(3.7e-3, 7.4e-3, 50)
        state = State(x=rng.uniform(0, 0.1, 50), y=rng.uniform(0, 0.1, 50), vx=np.zeros(50),
                      vy=np.zeros(50), r=radii, inv_mass=np.ones(50), Lx=0.1 + 0.01 * seed, Ly=0.1)
        attrs = {**point_values[base], "seed": seed, "n_steps": 1000 * seed, "time": 0.5,
                 "wall_seconds": 2.0, "ns_per_particle_step": 40.0, "pressure": 100.0 + seed,
                 "tau": -0.01 * seed, "coordination": 4.4, "coordination_nonrattler": 4.5,
                 "rattler_fraction": 0.02}
        write_netcdf(packing_dataset(state, attrs), root / "packings" / prep[base] / f"seed{seed}.nc")
        expected_area[seed] = float(np.pi * np.sum(radii**2) / (state.Lx * state.Ly))
    counts = db.build(manifest, root / "experiments.sqlite")
    assert counts["packings"] == 2 * 3  # two preparations (k differs), three seeds each
    with sqlite3.connect(root / "experiments.sqlite") as con:
        rows = con.execute("SELECT seed, status, n_steps, pressure, tau, area_fraction, prepare_method "
                           "FROM packings WHERE packing_id = ? ORDER BY seed", (prep[base],)).fetchall()
        joined = con.execute("SELECT COUNT(*) FROM packings JOIN points USING (packing_id) "
                             "WHERE points.k = 10000.0 AND status = 'ok'").fetchone()[0]
    assert [r[:5] for r in rows] == [(1, "ok", 1000, 101.0, -0.01), (2, "ok", 2000, 102.0, -0.02),
                                     (3, "missing", None, None, None)]
    assert [r[5] for r in rows[:2]] == pytest.approx([expected_area[1], expected_area[2]], rel=1e-12)
    assert rows[0][6] == "walls" and rows[2][5] is None
    assert joined == 2
    (root / "packings" / prep[base] / "seed3.nc").write_text("not a packing\n")
    db.build(manifest, root / "again.sqlite")
    with sqlite3.connect(root / "again.sqlite") as con:
        assert con.execute("SELECT status FROM packings WHERE packing_id = ? AND seed = 3",
                           (prep[base],)).fetchone() == ("unreadable",)
    from biaxial.failures import Failure, write_record

    (root / "packings" / prep[base] / "seed3.nc").unlink()
    write_record(root / "packings" / prep[base] / "seed3.nc", Failure("prepare", 3, 3, "stalled"),
                 point_values[base])
    db.build(manifest, root / "third.sqlite")
    with sqlite3.connect(root / "third.sqlite") as con:
        assert con.execute("SELECT status, failure FROM packings WHERE packing_id = ? AND seed = 3",
                           (prep[base],)).fetchone() == ("failed", "prepare failed (exit 3): stalled")


@pytest.fixture(scope="module")
def shared_database(tmp_path_factory):
    """One database for the tests that only query it."""
    root = tmp_path_factory.mktemp("shared")
    manifest, _ = make_results(root / "results")
    out = root / "results" / "experiments.sqlite"
    db.build(manifest, out)
    return out


@pytest.mark.parametrize(("statement", "named"), [
    ("ATTACH DATABASE '{tmp}/attached.sqlite' AS e", "ATTACH (or VACUUM INTO) '{tmp}/attached.sqlite'"),
    ("VACUUM INTO '{tmp}/copy.sqlite'", "ATTACH (or VACUUM INTO) '{tmp}/copy.sqlite'"),
    ("VACUUM", "VACUUM"),
    ("PRAGMA user_version = 7", "PRAGMA user_version = 7"),
    ("PRAGMA journal_mode = WAL", "PRAGMA journal_mode = WAL"),
    ("SELECT load_extension('{tmp}/ext')", "function load_extension"),
    ("INSERT INTO seed_sets VALUES ('x', 1, '[1]')", "INSERT seed_sets"),
    ("CREATE TEMP TABLE t AS SELECT * FROM runs", "a change of the schema (CREATE, DROP or ALTER)"),
    ("DETACH DATABASE main", "DETACH main"),
])
def test_sql_refuses_in_one_line_whatever_is_not_a_read_and_creates_no_file(shared_database, capsys,
                                                                             tmp_path, statement, named):
    out = shared_database
    before = sorted(tmp_path.rglob("*"))
    stamp = out.stat().st_mtime_ns
    assert cli_main(["db", "sql", "--db", str(out), statement.format(tmp=tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"biaxial db: error: query refused: the database is opened for reading only, and "
                   f"{named.format(tmp=tmp_path)} is not a read"]
    assert sorted(tmp_path.rglob("*")) == before and out.stat().st_mtime_ns == stamp
    assert sqlite3.connect(out).execute("PRAGMA user_version").fetchone()[0] == 0


@pytest.mark.parametrize("statement", [
    "SELECT COUNT(*) FROM runs",
    "WITH RECURSIVE c(n) AS (SELECT 1 UNION ALL SELECT n + 1 FROM c WHERE n < 3) SELECT max(n) FROM c",
    "PRAGMA table_info(runs)",
    "SELECT name FROM pragma_table_info('runs') WHERE name = 'seed'",
    "PRAGMA user_version",
    "SELECT name FROM sqlite_master WHERE type = 'table' AND name = 'fits'",
])
def test_sql_reads_pass_the_authorizer(shared_database, statement):
    out = shared_database
    names, rows = db.query(out, statement)
    assert names and rows


def test_db_build_on_a_full_disk_exits_5_in_one_line_and_leaves_nothing(tmp_path, capsys):
    from filesystems import FULL, mounted_tmpfs

    manifest, _ = make_results(tmp_path / "results")
    with mounted_tmpfs(tmp_path / "full", FULL) as full:
        out = full / "experiments.sqlite"
        assert cli_main(["db", "build", "--manifest", str(manifest), "--out", str(out)]) == 5
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"biaxial db: error: cannot write {str(out)!r}: ")
        assert "full" in err[0]
        assert list(full.iterdir()) == []


def test_a_study_with_moduli_has_their_runs_ensemble_and_linear_response_fits(tmp_path):
    from biaxial.failures import Failure, write_record
    from runfiles import write_moduli_run

    root = tmp_path / "results"
    manifest, members = make_results(root, seeds=(1, 2, 3), studies={"m": {}})
    (point,) = members["m"]
    point_dir = root / "points" / point
    values = yaml.safe_load((point_dir / "params.yaml").read_text())
    runs = [write_moduli_run(point_dir / "runs" / "moduli" / f"seed{s}.nc", s, values) for s in (1, 3)]
    failed = point_dir / "runs" / "moduli" / "seed2.nc"
    write_record(failed, Failure("moduli", 2, 3, "the packing is unjammed"), values, "moduli")
    seed_dir = point_dir / "seeds-1-3"
    ensemble.gather([runs[0], failed, runs[1]], seed_dir / "ensemble_moduli.nc", max_failed_fraction=0.5)
    fit = json.loads((seed_dir / "fit.json").read_text())
    fit["linear_response"] = {"parameters": {name: {**fit["parameters"]["B"], "value": 4800.0 + i,
                                                    "method": "linear_response"}
                                             for i, name in enumerate(("B", "G", "A0", "A0_over_2B"))}}
    (seed_dir / "fit.json").write_text(json.dumps(fit))
    content = yaml.safe_load(manifest.read_text())
    content["studies"]["m"]["protocols"] = ["moduli"]
    manifest.write_text(yaml.safe_dump(content))
    out = root / "experiments.sqlite"
    counts = db.build(manifest, out)
    assert counts["runs"] == 9 and counts["ensembles"] == 3 and counts["fits"] == 7 + 4
    with sqlite3.connect(out) as con:
        assert con.execute("SELECT seed, status, failure FROM runs WHERE protocol = 'moduli' "
                           "ORDER BY seed").fetchall() == [
            (1, "ok", None), (2, "failed", "moduli failed (exit 3): the packing is unjammed"),
            (3, "ok", None)]
        assert con.execute("SELECT n_realizations, n_samples FROM ensembles WHERE protocol = "
                           "'moduli'").fetchone() == (2, None)
        # the dynamic B keeps its name (the queries of the docs), the linear response's beside it
        assert con.execute("SELECT value, method FROM fits WHERE parameter = 'B'").fetchall() == [
            (1.5, "test")]
        assert con.execute("SELECT parameter, value FROM fits WHERE method = 'linear_response' "
                           "ORDER BY value").fetchall() == [
            ("B_linear_response", 4800.0), ("G_linear_response", 4801.0),
            ("A0_linear_response", 4802.0), ("A0_over_2B_linear_response", 4803.0)]
