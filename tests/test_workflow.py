"""The Snakemake workflow end to end: config validation, the smoke study, resuming, SLURM.

Every run happens in a temporary working directory (``snakemake -s <repo>/Snakefile -d TMP``),
never in the repository's results/.
"""

from __future__ import annotations

import json
import os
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

from biaxial import params, points

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "config" / "smoke.yaml"
FIGURES = ("fig3_isotropic", "fig4_shear", "fig5_shear_zoom", "fig6_anisotropy", "fig7_model")
FITTED = ("B", "G", "s_max", "A0", "A_max", "beta_A")


def snakemake(workdir: Path, *args: str, configfile: Path = SMOKE, timeout: float = 300) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", *args, "-s", str(REPO / "Snakefile"), "-d", str(workdir),
           "--configfile", str(configfile)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=workdir)


def job_counts(output: str) -> dict[str, int]:
    """The 'Job stats' table of a (dry) run, as {rule: count}."""
    lines = output[output.index("Job stats:"):].splitlines()[3:]
    counts = {}
    for line in lines:
        name, _, count = line.partition(" ")
        if name == "total" or not count.strip().isdigit():
            break
        counts[name] = int(count)
    return counts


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


@pytest.mark.parametrize(("change", "named"), [
    ({"parameters": {"kk": 1.0}}, "'kk' was unexpected"),
    ({"studies": {"smoke": {"n_particle": [100, 200]}}}, "'n_particle' was unexpected"),
    ({"studies": {"smoke": {"k": [1000.0, -5.0]}}}, "instance['k']"),
    ({"studies": {"smoke": {"k": [1000.0], "points": [{"p0": 5.0}]}}}, "study 'smoke': a study lists explicit 'points'"),
    ({"sweeps": {}}, "'sweeps' was unexpected"),
])
def test_bad_config_stops_before_any_job_naming_the_key(tmp_path, change, named):
    result = snakemake(tmp_path, "-n", configfile=write_config(tmp_path / "bad.yaml", **change))
    assert result.returncode != 0
    assert named in result.stderr + result.stdout
    assert not (tmp_path / "results").exists()


def test_paper_config_dry_run_is_the_full_study(tmp_path):
    result = snakemake(tmp_path, "-n", configfile=REPO / "config" / "config.yaml")
    assert result.returncode == 0, result.stderr
    counts = job_counts(result.stdout)
    assert counts == {"manifest": 1, "point_params": 1, "warmup": 1, "prepare": 100, "run": 200,
                      "gather": 2, "fit": 1, "predict": 1, "figures": 1, "sweep_table": 1,
                      "database": 1, "all": 1}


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
    workdir, elapsed = smoke
    assert elapsed < 120
    pid, values = smoke_point()
    point = workdir / "results" / "points" / pid
    assert points.point_id(params.read_config(point / "params.yaml")) == pid
    assert params.validate(params.read_config(point / "params.yaml")) == values
    seeds = points.seed_list(yaml.safe_load(SMOKE.read_text())["seeds"])
    for seed in seeds:
        for path in (point / "packings" / f"seed{seed}.nc", *(point / "runs" / p / f"seed{seed}.nc" for p in points.PROTOCOLS)):
            with xr.open_dataset(path) as ds:
                assert ds.attrs["seed"] == seed
        assert (workdir / "results" / "benchmarks" / pid / "prepare" / f"seed{seed}.tsv").stat().st_size > 0
        assert (workdir / "results" / "logs" / pid / "run" / "shear" / f"seed{seed}.log").is_file()
    for name in FIGURES:
        for ext in ("png", "pdf"):
            assert (point / "figures" / f"{name}.{ext}").stat().st_size > 1000
    for name in ("table1", "table2", "predict_errors"):
        for ext in ("md", "csv"):
            assert (point / f"{name}.{ext}").stat().st_size > 0
    fit = json.loads((point / "fit.json").read_text())
    assert fit["n_realizations"] == len(seeds) and set(FITTED) <= set(fit["parameters"])
    with xr.open_dataset(point / "predict.nc") as prediction:
        assert len(prediction.data_vars) > 0
    for rule in ("warmup", "database"):
        assert (workdir / "results" / "benchmarks" / f"{rule}.tsv").stat().st_size > 0
    for rule in ("fit", "predict", "figures"):
        assert (workdir / "results" / "benchmarks" / pid / f"{rule}.tsv").stat().st_size > 0
    for study in yaml.safe_load(SMOKE.read_text())["studies"]:
        table = (workdir / "results" / "studies" / study / "sweep.md").read_text()
        assert pid in table and "beta_A" in table


@pytest.mark.slow
def test_smoke_ensembles_agree_with_a_recomputation_from_the_runs(smoke):
    workdir, _ = smoke
    pid, values = smoke_point()
    point = workdir / "results" / "points" / pid
    seeds = points.seed_list(yaml.safe_load(SMOKE.read_text())["seeds"])
    for protocol in points.PROTOCOLS:
        runs = [xr.load_dataset(point / "runs" / protocol / f"seed{s}.nc") for s in seeds]
        with xr.open_dataset(point / f"ensemble_{protocol}.nc") as ens:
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
    assert job_counts(result.stdout) == {"manifest": 1, "point_params": 1, "prepare": n_seeds, "run": 2 * n_seeds,
                                         "gather": 2, "fit": 1, "predict": 1, "figures": 1,
                                         "sweep_table": 1, "database": 1, "all": 1}
    old, _ = smoke_point()
    assert f"point={old}" not in result.stdout


@pytest.mark.slow
def test_failing_job_names_seed_point_and_log(smoke, tmp_path):
    workdir, _ = smoke
    failing = write_config(tmp_path / "failing.yaml",
                           parameters={**yaml.safe_load(SMOKE.read_text())["parameters"], "prepare.max_time": 0.002})
    config = yaml.safe_load(failing.read_text())
    (pid,) = points.expand_studies(config["parameters"], config["studies"])[0]
    result = snakemake(workdir, "--cores", "1", f"results/points/{pid}/packings/seed2.nc", configfile=failing)
    assert result.returncode != 0
    log = f"results/logs/{pid}/prepare/seed2.log"
    assert f"prepare failed for point {pid}, seed 2 (exit 3); log: {log}" in result.stderr
    assert "biaxial prepare: error:" in (workdir / log).read_text()
    assert not (workdir / "results" / "points" / pid / "packings" / "seed2.nc").exists()


@pytest.mark.slow
def test_killed_workflow_resumes_without_redoing_finished_jobs(tmp_path):
    small = write_config(tmp_path / "small.yaml", parameters={**yaml.safe_load(SMOKE.read_text())["parameters"], "n_particles": 100})
    config = yaml.safe_load(small.read_text())
    (pid,) = points.expand_studies(config["parameters"], config["studies"])[0]
    point = tmp_path / "results" / "points" / pid
    target = f"results/points/{pid}/ensemble_shear.nc"
    cmd = [sys.executable, "-m", "snakemake", "--cores", "2", target, "-s", str(REPO / "Snakefile"),
           "-d", str(tmp_path), "--configfile", str(small)]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while len(list(point.glob("runs/shear/seed*.nc"))) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)  # snakemake and every job it started, as in a crash
    proc.wait()
    present = {path: path.stat().st_mtime_ns for path in point.rglob("*.nc")}
    assert any("runs" in path.parts for path in present), "no run had finished before the kill"
    assert not (point / "ensemble_shear.nc").exists(), "the workflow finished before it was killed"
    for path in present:
        xr.load_dataset(path)  # every file present is complete (atomic writes)

    subprocess.run([*cmd, "--unlock"], cwd=tmp_path, capture_output=True, check=True)
    # Jobs killed after their file was renamed into place but before Snakemake recorded them
    # are 'incomplete' for Snakemake and redone; every job it had recorded must stay as it is.
    dry = subprocess.run([*cmd, "-n"], cwd=tmp_path, capture_output=True, text=True)
    report = dry.stdout + dry.stderr
    incomplete = {tmp_path / line.strip() for line in report[report.find("Incomplete files:"):].splitlines()[1:]
                  if line.strip().startswith("results/")} if "Incomplete files:" in report else set()
    finished = {path: mtime for path, mtime in present.items() if path not in incomplete}
    assert finished, "no job had been recorded as finished before the kill"
    resumed = subprocess.run([*cmd, "--rerun-incomplete"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert {path: path.stat().st_mtime_ns for path in finished} == finished
    with xr.open_dataset(point / "ensemble_shear.nc") as ens:
        assert ens.sizes["realization"] == 3
    assert sorted(p.name for p in point.glob("runs/shear/*.nc")) == ["seed1.nc", "seed2.nc", "seed3.nc"]


@pytest.mark.slurm
@pytest.mark.skipif(os.environ.get("BIAXIAL_TEST_SLURM") != "1",
                    reason="needs root and apt-get: set BIAXIAL_TEST_SLURM=1 to start a local SLURM")
def test_smoke_through_the_slurm_profile(tmp_path):
    result = subprocess.run(["bash", str(REPO / "tools" / "slurm-local.sh"), str(tmp_path)],
                            capture_output=True, text=True, timeout=1800)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    pid, _ = smoke_point()
    assert (tmp_path / "results" / "experiments.sqlite").stat().st_size > 0
    assert (tmp_path / "results" / "points" / pid / "figures" / "fig7_model.png").stat().st_size > 1000
