"""The timings table of a workflow from synthetic benchmark and run files."""

import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr

from biaxial.accuracy.costs import SAMPLING_S
from biaxial.errors import InputFileError
from biaxial.files import write_netcdf
from biaxial.report.timings import job_kind, read_jobs, timing_rows, timings_markdown

HEADER = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


H = SAMPLING_S / 2  # half of Snakemake's sampling interval


def benchmark(path: Path, wall: float, cpu: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER + f"{wall}\t0:00:00\t1\t1\t1\t1\t0\t0\t90\t{cpu}\n")


def simulation_output(path: Path, wall_seconds: float, n_steps: int, n_particles: int) -> None:
    write_netcdf(xr.Dataset(attrs={"wall_seconds": wall_seconds, "n_steps": n_steps,
                                   "n_particles": n_particles}), path)


@pytest.fixture
def results(tmp_path):
    """A workflow's results: warm-up, two preparations (one long: its benchmark's CPU time is
    sampled short), an isotropic and a long shear run, a gather and a fit."""
    bench = tmp_path / "benchmarks"
    benchmark(bench / "warmup.tsv", 20.0, 18.0)
    benchmark(bench / "packings/prep1/seed1.tsv", 3.0, 2.5)
    benchmark(bench / "packings/prep1/seed2.tsv", 40.0, 16.0)  # sampled to 30 s only
    simulation_output(tmp_path / "packings/prep1/seed1.nc", 1.9, 60000, 1000)
    simulation_output(tmp_path / "packings/prep1/seed2.nc", 38.5, 70000, 1000)
    benchmark(bench / "point1/run/isotropic/seed1.tsv", 2.5, 2.25)
    simulation_output(tmp_path / "points/point1/runs/isotropic/seed1.nc", 1.0, 25000, 1000)
    benchmark(bench / "point1/run/shear/seed1.tsv", 100.0, 31.0)
    simulation_output(tmp_path / "points/point1/runs/shear/seed1.nc", 98.0, 120000, 1000)
    benchmark(bench / "point1/seeds-1-2/gather/shear.tsv", 1.5, 1.0)
    benchmark(bench / "point1/seeds-1-2/fit.tsv", 2.0, 1.75)
    return tmp_path


def test_job_kinds_follow_the_benchmark_paths():
    assert job_kind(Path("warmup.tsv")) == "warmup"
    assert job_kind(Path("packings/abc/seed12.tsv")) == "prepare"
    assert job_kind(Path("packings/abc/params.tsv")) == "params"
    assert job_kind(Path("manifest.tsv")) == "params"
    assert job_kind(Path("p1/run/shear/seed3.tsv")) == "shear"
    assert job_kind(Path("p1/seeds-1-3/gather/isotropic.tsv")) == "gather"
    assert job_kind(Path("p1/seeds-1-3/figures.tsv")) == "figures"
    assert job_kind(Path("studies/paper/study_tables.tsv")) == "study_tables"
    assert job_kind(Path("accuracy/report.tsv")) == "accuracy report"


def test_rows_sum_cpu_and_wall_per_kind_and_long_jobs_take_their_own_wall_seconds(results):
    rows = {row["job kind"]: row for row in timing_rows(read_jobs(results))}
    assert list(rows) == ["warmup", "prepare", "isotropic", "shear", "gather", "fit", "total"]
    # a short job's CPU time is its last sample plus half a sampling interval (H); the long
    # preparation: its own 38.5 s plus the start-up the short one measures (2.5 + H - 1.9 s
    # CPU); the long shear run, with no short one: 98 s plus its 2 s outside; the long warm-up
    # (no output file) keeps its sampled 18 s
    startup = 2.5 + H - 1.9
    assert rows["prepare"]["CPU s"] == pytest.approx(2.5 + H + 38.5 + startup)
    assert rows["prepare"]["CPU from output files"] == 1
    assert rows["shear"]["CPU s"] == pytest.approx(100.0)
    assert rows["shear"]["CPU from output files"] == 1
    assert rows["isotropic"]["CPU s"] == pytest.approx(2.25 + H)
    assert rows["prepare"]["wall s"] == pytest.approx(43.0)
    total = 18.0 + (2.5 + H + 38.5 + startup) + (2.25 + H) + 100.0 + (1.0 + H) + (1.75 + H)
    assert rows["total"]["CPU s"] == pytest.approx(total)
    assert rows["total"]["jobs"] == 7
    assert rows["shear"]["CPU share"] == f"{100.0 / total:.1%}"
    assert rows["shear"]["particle-steps"] == 120000 * 1000
    assert rows["shear"]["ns per particle-step"] == pytest.approx(98.0 * 1e9 / 1.2e8)
    assert rows["prepare"]["ns per particle-step"] == pytest.approx(40.4 * 1e9 / 1.3e8)
    assert rows["gather"]["particle-steps"] is None


def test_a_long_job_without_an_output_file_keeps_its_sampled_cpu_time(results):
    benchmark(results / "benchmarks/point1/seeds-1-2/figures.tsv", 50.0, 31.0)
    rows = {row["job kind"]: row for row in timing_rows(read_jobs(results))}
    assert rows["figures"]["CPU s"] == 31.0 and rows["figures"]["CPU from output files"] == 0


def test_markdown_table_and_command(results):
    text = timings_markdown(timing_rows(read_jobs(results)))
    assert text.splitlines()[0].startswith("| job kind | jobs | CPU s | wall s | CPU share |")
    assert len(text.splitlines()) == 2 + 7
    done = subprocess.run([sys.executable, "-m", "biaxial.cli", "timings", "--results", str(results)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout == text


def test_no_benchmark_files_is_an_input_error(tmp_path):
    with pytest.raises(InputFileError, match="no Snakemake benchmark files"):
        read_jobs(tmp_path)
    done = subprocess.run([sys.executable, "-m", "biaxial.cli", "timings", "--results", str(tmp_path)],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "benchmark files" in done.stderr
