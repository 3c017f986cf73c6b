"""The Snakemake workflow end to end: config validation, the smoke study, shared packings,
seeds per study, the study directories, the report, resuming, SLURM.

Every run happens in a temporary working directory (``snakemake -s <repo>/Snakefile -d TMP``),
never in the repository's results/.
"""

from __future__ import annotations

import base64
import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from biaxial import failures, params
from biaxial.params import points
from workflow_runs import REPO, SMOKE, job_counts, snakemake

FIGURES = ("fig3_isotropic", "fig4_shear", "fig5_shear_zoom", "fig6_anisotropy", "fig7_model")
FITTED = ("B", "G", "s_max", "A0", "A_max", "beta_A")


def write_config(path: Path, **changes) -> Path:
    config = yaml.safe_load(SMOKE.read_text())
    config.update(changes)
    path.write_text(yaml.safe_dump(config))
    return path


def smoke_point() -> tuple[str, dict]:
    config = yaml.safe_load(SMOKE.read_text())
    found, members = points.expand_studies(config["parameters"], config["studies"])
    (pid,) = found
    return pid, found[pid]


def smoke_seeds() -> list[int]:
    return points.seed_list(yaml.safe_load(SMOKE.read_text())["seeds"])


def smoke_dirs(workdir: Path) -> tuple[Path, Path, Path]:
    """The smoke point's directory, its seed-set directory and its packing directory."""
    pid, values = smoke_point()
    point = workdir / "results" / "points" / pid
    packings = workdir / "results" / "packings" / points.preparation_id(values)
    return point, point / points.seed_set_id(smoke_seeds()), packings


def job_outputs(output: str) -> list[str]:
    """Every output file of the jobs of a dry run (the 'output:' lines)."""
    return [path.strip() for line in output.splitlines() if line.strip().startswith("output:")
            for path in line.split(":", 1)[1].split(",")]


@pytest.mark.parametrize(("change", "named"), [
    ({"parameters": {"kk": 1.0}}, "config: parameters: unknown parameter 'kk'"),
    ({"studies": {"smoke": {"n_particle": [100, 200]}}}, "study 'smoke', point 1: unknown parameter 'n_particle'"),
    ({"studies": {"smoke": {"k": [1000.0, -5.0]}}}, "study 'smoke', point 2: parameter 'k': -5.0"),
    ({"studies": {"smoke": {"k": [1000.0], "points": [{"p0": 5.0}]}}}, "study 'smoke': a study lists explicit 'points'"),
    ({"sweeps": {}}, "'sweeps' was unexpected"),
    ({"parameters": {"n_particles": 200001}}, "parameters: parameter 'n_particles': 200001 is greater than the maximum of 200000"),
    ({"studies": {"smoke": {}, "big": {"n_particles": [300, 250000]}}}, "study 'big', point 2: parameter 'n_particles'"),
    ({"studies": {"smoke": {"seeds": [1, 1]}}}, "instance['studies']['smoke']['seeds']"),
    ({"studies": {"smoke": {"seeds": 0}}}, "instance['studies']['smoke']['seeds']"),
    ({"studies": {"smoke": {"shear": {"durations": [0.2]}}}}, "'shear.durations'"),
    ({"fit": {"n_bootstrap": 0}}, "config: fit option 'n_bootstrap' (--n-bootstrap) must be >= 1, got 0"),
    ({"fit": {"plateau": 0.3}}, "config: fit: unknown option 'plateau'"),
    ({"studies": {"smoke": {"fit": 0.6}}}, "instance['studies']['smoke']['fit']"),
    ({"studies": {"smoke": {"fit": {"plateau": 0.3}}}},
     "config: study 'smoke': fit: unknown option 'plateau'"),
    ({"fit": {"plateau_end": 0.5}, "studies": {"smoke": {"fit": {"plateau_fraction": 0.6}}}},
     "config: study 'smoke': fit options 'plateau_fraction' = 0.6 and 'plateau_end' = 0.5"),
])
def test_bad_config_stops_before_any_job_naming_the_key(tmp_path, change, named):
    result = snakemake(tmp_path, "-n", configfile=write_config(tmp_path / "bad.yaml", **change))
    assert result.returncode != 0
    assert named in result.stderr + result.stdout
    message = [line for line in (result.stderr + result.stdout).splitlines() if named in line]
    assert message[0].startswith("config: ")  # one line naming the key
    assert not (tmp_path / "results").exists()


def test_paper_config_dry_run_is_the_full_study(tmp_path):
    result = snakemake(tmp_path, "-n", configfile=REPO / "config" / "config.yaml")
    assert result.returncode == 0, result.stderr
    counts = job_counts(result.stdout)
    assert counts == {"manifest": 1, "point_params": 1, "packing_params": 1, "warmup": 1,
                      "prepare": 100, "run": 200, "gather": 2, "fit": 1, "predict": 1,
                      "figures": 1, "study_tables": 1, "study_record": 1, "study_point": 1, "database": 1,
                      "all": 1}
    assert "results/points/" in result.stdout and "/seeds-1-100/fit.json" in result.stdout


def test_nested_parameters_and_study_values_are_the_flat_ones(tmp_path):
    flat = write_config(tmp_path / "flat.yaml", studies={"smoke": {}, "rate": {"shear.duration": [0.2]}})
    config = yaml.safe_load(SMOKE.read_text())
    nested_parameters = {key: value for key, value in config["parameters"].items() if "." not in key}
    for key, value in config["parameters"].items():
        if "." in key:
            group, name = key.split(".")
            nested_parameters.setdefault(group, {})[name] = value
    nested = write_config(tmp_path / "nested.yaml", parameters=nested_parameters,
                          studies={"smoke": {}, "rate": {"shear": {"duration": [0.2]}}})
    runs = [snakemake(tmp_path, "-n", configfile=path) for path in (flat, nested)]
    assert all(run.returncode == 0 for run in runs), runs[1].stderr
    assert job_counts(runs[0].stdout) == job_counts(runs[1].stdout)
    assert sorted(job_outputs(runs[0].stdout)) == sorted(job_outputs(runs[1].stdout))


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """The smoke config run to completion with `snakemake --cores 2`, and its wall time."""
    workdir = tmp_path_factory.mktemp("smoke")
    start = time.monotonic()
    result = snakemake(workdir, "--cores", "2")
    elapsed = time.monotonic() - start
    assert result.returncode == 0, result.stderr[-3000:]
    print(f"smoke workflow: {elapsed:.1f} s wall")
    return workdir, elapsed


@pytest.mark.slow
def test_smoke_makes_every_output(smoke):
    workdir, _ = smoke
    pid, values = smoke_point()
    point, ensemble_dir, packings = smoke_dirs(workdir)
    assert points.point_id(params.validate(params.read_config(point / "params.yaml"))) == pid
    assert params.validate(params.read_config(point / "params.yaml")) == values
    assert params.read_config(packings / "params.yaml") == params.preparation_parameters(values)
    seeds = smoke_seeds()
    for seed in seeds:
        for path in (packings / f"seed{seed}.nc", *(point / "runs" / p / f"seed{seed}.nc" for p in points.PROTOCOLS)):
            with xr.open_dataset(path) as ds:
                assert ds.attrs["seed"] == seed
        assert (workdir / "results" / "logs" / pid / "run" / "shear" / f"seed{seed}.log").is_file()
    for name in FIGURES:
        for ext in ("png", "pdf"):
            assert (ensemble_dir / "figures" / f"{name}.{ext}").stat().st_size > 1000
    for name in ("table1", "table2", "predict_errors"):
        for ext in ("md", "csv"):
            assert (ensemble_dir / f"{name}.{ext}").stat().st_size > 0
    fit = json.loads((ensemble_dir / "fit.json").read_text())
    assert fit["n_realizations"] == len(seeds) and set(FITTED) <= set(fit["parameters"])
    with xr.open_dataset(ensemble_dir / "predict.nc") as prediction:
        assert len(prediction.data_vars) > 0
    assert (workdir / "results" / "benchmarks" / "database.tsv").stat().st_size > 0
    # the simulations run in threads of Snakemake's process: no benchmark of their own (it
    # would measure the whole process), their CPU time in their files
    assert not list((workdir / "results" / "benchmarks").rglob("seed*.tsv"))
    for path in (packings / "seed1.nc", point / "runs" / "shear" / "seed1.nc", workdir / "results" / "warmup" / "shear.nc"):
        with xr.open_dataset(path) as ds:
            assert 0 < ds.attrs["cpu_seconds"] and 0 < ds.attrs["wall_seconds"]
    for rule in ("fit", "predict", "figures"):
        assert (workdir / "results" / "benchmarks" / pid / ensemble_dir.name / f"{rule}.tsv").stat().st_size > 0
    for study in yaml.safe_load(SMOKE.read_text())["studies"]:
        table = (workdir / "results" / "studies" / study / "sweep.md").read_text()
        assert "| base |" in table and "beta_A" in table


@pytest.mark.slow
def test_smoke_study_directory_names_its_point_and_lists_table2(smoke):
    workdir, _ = smoke
    pid, _ = smoke_point()
    _, ensemble_dir, _ = smoke_dirs(workdir)
    study = workdir / "results" / "studies" / "smoke"
    link = study / "base"
    assert link.is_symlink() and not os.path.isabs(os.readlink(link))
    assert link.resolve() == ensemble_dir.resolve()
    assert (link / "figures" / "fig7_model.png").stat().st_size > 1000
    index = (study / "index.md").read_text()
    row = next(line for line in index.splitlines() if line.startswith("| [base](base/)"))
    fit = json.loads((ensemble_dir / "fit.json").read_text())
    assert pid in row and ensemble_dir.name in row
    for name in ("B", "beta_A"):
        assert f"{fit['parameters'][name]['value']:.5g}" in row
    manifest = yaml.safe_load((workdir / "results" / "studies.yaml").read_text())
    assert manifest["studies"]["smoke"] == {"seed_set": ensemble_dir.name, "points": {"base": pid}}
    assert manifest["seed_sets"][ensemble_dir.name] == smoke_seeds()
    assert manifest["packings"] == {smoke_dirs(workdir)[2].name: [pid]}


@pytest.mark.slow
def test_report_holds_the_figures_and_tables_with_captions(smoke, tmp_path):
    workdir, _ = smoke
    _, ensemble_dir, _ = smoke_dirs(workdir)
    report = tmp_path / "report.html"
    result = snakemake(workdir, "--report", str(report))
    assert result.returncode == 0, result.stderr[-3000:]
    assert "ERROR" not in result.stderr  # every caption renders
    html = report.read_text()
    embedded = [ensemble_dir / "figures" / f"{name}.png" for name in FIGURES]
    embedded += [ensemble_dir / f"{name}.csv" for name in ("table1", "table2")]
    embedded += [workdir / "results" / "studies" / "smoke" / "sweep.csv"]
    for path in embedded:
        assert base64.b64encode(path.read_bytes()).decode() in html, path.name
    pid, _ = smoke_point()
    for caption in (f"Fig. 3, isotropic compression of point <tt class=\\\"docutils literal\\\">{pid}</tt>",
                    "Fig. 7, the model against the DEM", "Table 2 of point",
                    "Study <tt class=\\\"docutils literal\\\">smoke</tt>: one row per point"):
        assert caption in html, caption


@pytest.mark.slow
def test_packing_from_the_preparation_parameters_is_the_packing_of_the_full_set(smoke, tmp_path):
    workdir, _ = smoke
    point, _, packings = smoke_dirs(workdir)
    again = tmp_path / "seed1.nc"
    subprocess.run([sys.executable, "-m", "biaxial.cli", "prepare", "--seed", "1", "--config",
                    str(point / "params.yaml"), "--out", str(again)], check=True, capture_output=True)
    with xr.open_dataset(packings / "seed1.nc") as shared, xr.open_dataset(again) as full:
        for name in ("x", "y", "r", "vx", "vy"):
            np.testing.assert_array_equal(shared[name].values, full[name].values)
        assert (shared.attrs["Lx"], shared.attrs["Ly"]) == (full.attrs["Lx"], full.attrs["Ly"])


@pytest.mark.slow
def test_smoke_ensembles_agree_with_a_recomputation_from_the_runs(smoke):
    workdir, _ = smoke
    pid, values = smoke_point()
    point, ensemble_dir, _ = smoke_dirs(workdir)
    seeds = smoke_seeds()
    for protocol in points.PROTOCOLS:
        runs = [xr.load_dataset(point / "runs" / protocol / f"seed{s}.nc") for s in seeds]
        with xr.open_dataset(ensemble_dir / f"ensemble_{protocol}.nc") as ens:
            assert ens.sizes == {"realization": len(seeds), "sample": values["n_samples"]}
            assert ens["seed"].values.tolist() == seeds
            assert ens.attrs["n_realizations"] == len(seeds) and ens.attrs["protocol"] == protocol
            for name in ("sigma_v", "tau", "B", "G", "A", "anisotropy", "coordination"):
                stacked = np.stack([run[name].values for run in runs])
                np.testing.assert_allclose(ens[f"{name}_mean"].values, stacked.mean(axis=0), rtol=1e-12, atol=0)
                np.testing.assert_allclose(ens[f"{name}_std"].values, stacked.std(axis=0, ddof=1), rtol=1e-12, atol=0)
            np.testing.assert_allclose(ens[ensemble_driving(protocol)].values, runs[0][ensemble_driving(protocol)].values)


def ensemble_driving(protocol: str) -> str:
    return {"isotropic": "eps_v", "shear": "gamma"}[protocol]


@pytest.mark.slow
def test_smoke_database_rows(smoke):
    workdir, _ = smoke
    pid, _ = smoke_point()
    n_seeds = len(points.seed_list(yaml.safe_load(SMOKE.read_text())["seeds"]))
    con = sqlite3.connect(workdir / "results" / "experiments.sqlite")
    assert con.execute("SELECT study, point_id FROM studies").fetchall() == [("smoke", pid)]
    assert con.execute("SELECT COUNT(*) FROM runs WHERE status = 'ok'").fetchone()[0] == 2 * n_seeds
    assert con.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 2 * n_seeds
    assert con.execute("SELECT MIN(wall_seconds) > 0, MIN(n_steps) > 0 FROM runs").fetchone() == (1, 1)
    assert con.execute("SELECT COUNT(*) FROM ensembles WHERE n_realizations = ?", (n_seeds,)).fetchone()[0] == 2
    fitted = {row[0] for row in con.execute("SELECT parameter FROM fits WHERE point_id = ?", (pid,))}
    assert set(FITTED) <= fitted
    seed_set = points.seed_set_id(smoke_seeds())
    assert con.execute("SELECT DISTINCT seed_set FROM fits").fetchall() == [(seed_set,)]
    assert con.execute("SELECT DISTINCT loading, prepare_method FROM runs").fetchall() == [("dynamic", "walls")]
    assert con.execute("SELECT name, seed_set FROM studies").fetchall() == [("base", seed_set)]
    result = subprocess.run([sys.executable, "-m", "biaxial.cli", "db", "runs", "--db", str(workdir / "results" / "experiments.sqlite"),
                             "--where", "protocol=shear"], capture_output=True, text=True, check=True)
    assert len(result.stdout.strip().splitlines()) == 1 + n_seeds


@pytest.mark.slow
def test_smoke_rerun_has_nothing_to_do_and_a_new_sweep_value_runs_only_its_point(smoke, tmp_path):
    workdir, _ = smoke
    result = snakemake(workdir, "-n")
    assert result.returncode == 0 and "Nothing to be done" in result.stdout + result.stderr
    config = yaml.safe_load(SMOKE.read_text())
    sweep = write_config(tmp_path / "sweep.yaml", studies={**config["studies"], "stiffness": {"k": [10000.0, 20000.0]}})
    result = snakemake(workdir, "-n", configfile=sweep)
    assert result.returncode == 0, result.stderr
    n_seeds = len(points.seed_list(config["seeds"]))
    assert job_counts(result.stdout) == {"manifest": 1, "point_params": 1, "packing_params": 1,
                                         "prepare": n_seeds, "run": 2 * n_seeds, "gather": 2,
                                         "fit": 1, "predict": 1, "figures": 1, "study_tables": 1,
                                         "study_record": 1, "study_point": 2, "database": 1,
                                         "all": 1}
    old, _ = smoke_point()
    assert not [path for path in job_outputs(result.stdout) if old in path]


@pytest.mark.slow
def test_a_protocol_only_change_prepares_nothing(smoke, tmp_path):
    # a faster shear ramp and ramps at a smaller time step next to the smoke point: both
    # start from the smoke point's packings, so the dry run lists runs but no preparation
    workdir, _ = smoke
    config = yaml.safe_load(SMOKE.read_text())
    protocol_only = write_config(tmp_path / "rate.yaml", studies={
        **config["studies"], "rate": {"shear.duration": [0.2, 0.4]}, "dt": {"dt_fraction": [0.01]}})
    result = snakemake(workdir, "-n", configfile=protocol_only)
    assert result.returncode == 0, result.stderr
    counts = job_counts(result.stdout)
    n_seeds = len(smoke_seeds())
    assert "prepare" not in counts and "packing_params" not in counts
    assert counts["point_params"] == 2 and counts["run"] == 2 * 2 * n_seeds
    _, _, packings = smoke_dirs(workdir)
    used = set(re.findall(r"results/packings/([0-9a-f]+)/seed\d+\.nc", result.stdout))
    assert used == {packings.name}  # the new runs start from the smoke point's packings


@pytest.mark.slow
def test_a_study_with_fewer_seeds_leaves_the_full_ensemble_and_fit_alone(smoke, tmp_path):
    workdir, _ = smoke
    config = yaml.safe_load(SMOKE.read_text())
    few = write_config(tmp_path / "few.yaml", studies={
        **config["studies"], "few": {"seeds": 2}, "odd": {"seeds": [1, 3]}})
    result = snakemake(workdir, "-n", configfile=few)
    assert result.returncode == 0, result.stderr
    assert job_counts(result.stdout) == {"manifest": 1, "gather": 4, "fit": 2, "predict": 2,
                                         "figures": 2, "study_tables": 2, "study_record": 2,
                                         "study_point": 2, "database": 1, "all": 1}
    _, ensemble_dir, _ = smoke_dirs(workdir)
    made = [path for path in job_outputs(result.stdout) if "/points/" in path]
    labels = {"seeds-1-2", points.seed_set_id([1, 3])}
    assert made and all(path.split("/")[3] in labels for path in made)
    assert {path.split("/")[3] for path in made} == labels
    assert not [path for path in job_outputs(result.stdout) if ensemble_dir.name in path]


@pytest.mark.slow
def test_a_study_with_fit_options_of_its_own_refits_beside_the_others_fit(smoke, tmp_path):
    workdir, _ = smoke
    config = yaml.safe_load(SMOKE.read_text())
    own = {"plateau_fraction": 0.5, "plateau_end": 0.9}
    changed = write_config(tmp_path / "own_fit.yaml", studies={
        **config["studies"], "long": {"fit": own}})
    result = snakemake(workdir, "-n", "-p", configfile=changed)
    assert result.returncode == 0, result.stderr
    # the same point, runs and seeds: no simulation, one more fit under a label of its own
    assert job_counts(result.stdout) == {"manifest": 1, "gather": 2, "fit": 1, "predict": 1,
                                         "figures": 1, "study_tables": 1, "study_record": 1,
                                         "study_point": 1, "database": 1, "all": 1}
    label = points.seed_set_id(smoke_seeds(), own)
    _, smoke_set, _ = smoke_dirs(workdir)
    made = [path for path in job_outputs(result.stdout) if "/points/" in path]
    assert made and {path.split("/")[3] for path in made} == {label}
    (fit_command,) = [line for line in result.stdout.splitlines() if "biaxial fit " in line]
    # the config's fit options with the study's own over them
    for key, value in {**config.get("fit", {}), **own}.items():
        assert f"--{key.replace('_', '-')} {value}" in fit_command
    assert f"/{label}/fit.json" in fit_command and f"/{smoke_set.name}/" not in fit_command


@pytest.mark.slow
def test_failing_job_names_seed_point_and_log(smoke, tmp_path):
    workdir, _ = smoke
    # a study of its own: the smoke study's links are the smoke config's (study.yaml)
    failing = write_config(tmp_path / "failing.yaml", studies={"failing": {}},
                           parameters={**yaml.safe_load(SMOKE.read_text())["parameters"], "prepare.max_time": 0.002})
    config = yaml.safe_load(failing.read_text())
    found = points.expand_studies(config["parameters"], config["studies"])[0]
    (pid,) = found
    prep = points.preparation_id(found[pid])
    packing = workdir / "results" / "packings" / prep / "seed2.nc"
    # a failed simulation: its job leaves a failure record, and the workflow's last lines name it
    result = snakemake(workdir, "--cores", "1", f"results/packings/{prep}/seed2.nc", configfile=failing)
    assert result.returncode == 0, result.stderr[-2000:]
    assert f"results/packings/{prep}/seed2.nc: prepare failed (exit 3)" in result.stderr
    assert "biaxial prepare: error:" in (workdir / f"results/logs/packings/{prep}/seed2.log").read_text()
    assert failures.read_record(packing).stage == "prepare"
    # any other failure fails its job, which names its stage, point, seed and log
    packing.write_bytes(b"not a netCDF file")
    failures.attempts_path(packing).unlink()
    run = f"results/points/{pid}/runs/shear/seed2.nc"
    result = snakemake(workdir, "--cores", "1", run, configfile=failing)
    assert result.returncode != 0
    log = f"results/logs/{pid}/run/shear/seed2.log"
    assert f"run shear failed for point {pid}, seed 2 (exit 2); log: {log}" in result.stderr
    assert "biaxial run: error:" in (workdir / log).read_text()
    assert not (workdir / run).exists()


@pytest.mark.slow
def test_killed_workflow_resumes_without_redoing_finished_jobs(tmp_path):
    small = write_config(tmp_path / "small.yaml", parameters={**yaml.safe_load(SMOKE.read_text())["parameters"], "n_particles": 100})
    config = yaml.safe_load(small.read_text())
    found = points.expand_studies(config["parameters"], config["studies"])[0]
    (pid,) = found
    point = tmp_path / "results" / "points" / pid
    packings = tmp_path / "results" / "packings" / points.preparation_id(found[pid])
    seed_set = points.seed_set_id(config["seeds"])
    target = f"results/points/{pid}/{seed_set}/ensemble_shear.nc"
    cmd = [sys.executable, "-m", "snakemake", "--cores", "2", target, "-s", str(REPO / "Snakefile"),
           "-d", str(tmp_path), "--configfile", str(small)]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while len(list(point.glob("runs/shear/seed*.nc"))) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)  # snakemake and every job it started, as in a crash
    proc.wait()
    present = {path: path.stat().st_mtime_ns for path in [*point.rglob("*.nc"), *packings.rglob("*.nc")]}
    assert any("runs" in path.parts for path in present), "no run had finished before the kill"
    assert not (point / seed_set / "ensemble_shear.nc").exists(), "the workflow finished before it was killed"
    for path in present:
        xr.load_dataset(path)  # every file present is complete (atomic writes)

    subprocess.run([*cmd, "--unlock"], cwd=tmp_path, capture_output=True, check=True)
    # Jobs killed after their file was renamed into place but before Snakemake recorded them
    # are 'incomplete' for Snakemake and redone; every job it had recorded must stay as it is.
    # (a dry run without the workflow profile lists them: the profile would rerun them)
    dry = subprocess.run([*cmd, "-n", "--workflow-profile", "none"], cwd=tmp_path,
                         capture_output=True, text=True)
    report = dry.stdout + dry.stderr
    incomplete = {tmp_path / line.strip() for line in report[report.find("Incomplete files:"):].splitlines()[1:]
                  if line.strip().startswith("results/")} if "Incomplete files:" in report else set()
    finished = {path: mtime for path, mtime in present.items() if path not in incomplete}
    assert finished, "no job had been recorded as finished before the kill"
    # resumed by the same command: Snakemake reads the local profile (profiles/default beside
    # the Snakefile) on its own; its --rerun-incomplete, and its greedy scheduler among a
    # random subsample of the ready jobs must still finish the whole DAG
    resumed = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert {path: path.stat().st_mtime_ns for path in finished} == finished
    with xr.open_dataset(point / seed_set / "ensemble_shear.nc") as ens:
        assert ens.sizes["realization"] == 3
    assert sorted(p.name for p in point.glob("runs/shear/*.nc")) == ["seed1.nc", "seed2.nc", "seed3.nc"]


@pytest.mark.slow
def test_a_batch_runs_its_simulations_in_threads_of_its_snakemake(tmp_path):
    # a SLURM batch's Snakemake runs in remote mode, started by the executor plugin without
    # --force-use-threads: its simulation jobs must still run in its threads, not each in a
    # Snakemake process of its own ("spawned job" in Snakemake's verbose log)
    _, _, packings = smoke_dirs(tmp_path)
    target = (packings / "seed1.nc").relative_to(tmp_path)
    result = snakemake(tmp_path, str(target), "--mode", "remote", "--verbose", "--cores", "1")
    assert result.returncode == 0, result.stderr[-3000:]
    assert (packings / "seed1.nc").is_file()
    assert "spawned job" not in result.stdout + result.stderr
    assert "prepared 300 discs (seed 1)" in (tmp_path / "results/logs/packings" / packings.name / "seed1.log").read_text()


@pytest.mark.slurm
@pytest.mark.skipif(os.environ.get("BIAXIAL_TEST_SLURM") != "1",
                    reason="needs root and apt-get: set BIAXIAL_TEST_SLURM=1 to start a local SLURM")
def test_smoke_through_the_slurm_profile(tmp_path):
    result = subprocess.run(["bash", str(REPO / "tools" / "slurm-local.sh"), str(tmp_path)],
                            capture_output=True, text=True, timeout=1800)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    pid, _ = smoke_point()
    assert (tmp_path / "results" / "experiments.sqlite").stat().st_size > 0
    _, ensemble_dir, _ = smoke_dirs(tmp_path)
    assert (ensemble_dir / "figures" / "fig7_model.png").stat().st_size > 1000


def test_conda_environment_holds_the_package_dependencies():
    from importlib.metadata import requires

    from packaging.requirements import Requirement

    env = yaml.safe_load((REPO / "workflow" / "envs" / "biaxial.yaml").read_text())
    conda_names = {"matplotlib-base": "matplotlib", "snakemake-minimal": "snakemake"}
    listed = {}
    for entry in env["dependencies"]:
        if isinstance(entry, str):
            name, _, spec = entry.partition(" ")
            listed[conda_names.get(name, name).lower()] = spec.replace(" ", "")
    needed = [Requirement(text) for text in requires("biaxial") if "extra ==" not in text]
    assert needed
    for requirement in needed:
        assert listed.get(requirement.name.lower()) == str(requirement.specifier), requirement.name
    (pip,) = [entry["pip"] for entry in env["dependencies"] if isinstance(entry, dict)]
    assert pip == ["-e ../.."]  # the package itself, from the repository
    rules = (REPO / "workflow" / "rules").glob("*.smk")
    uses = {line.strip() for path in rules for line in path.read_text().splitlines()
            if "envs/" in line}
    assert uses == {'"../envs/biaxial.yaml"'}


@pytest.mark.parametrize("config", sorted((REPO / "config").glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_config_makes_a_dag(tmp_path, config):
    result = snakemake(tmp_path, "-n", configfile=config)
    assert result.returncode == 0, result.stderr[-2000:]
    assert job_counts(result.stdout)["prepare"] >= 1
