"""The timings table and the overhead ratio of a workflow from synthetic output and benchmark
files."""

import math
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr
from snakemake.benchmark import BENCHMARK_INTERVAL_SHORT

from biaxial.errors import InputFileError, ParameterError
from biaxial.files import write_netcdf
from biaxial.report.timings import (
    SAMPLING_S,
    job_kind,
    measured_cpu,
    overhead_ratio,
    read_benchmark,
    read_jobs,
    timing_rows,
    timings_markdown,
)

HEADER = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


H = SAMPLING_S / 2  # half of Snakemake's sampling interval


def benchmark(path: Path, wall: float, cpu: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER + f"{wall}\t0:00:00\t1\t1\t1\t1\t0\t0\t90\t{cpu}\n")


def simulation_output(path: Path, wall_seconds: float, n_steps: int, n_particles: int,
                      cpu_seconds: float | None = None) -> None:
    attrs = {"wall_seconds": wall_seconds, "n_steps": n_steps, "n_particles": n_particles}
    if cpu_seconds is not None:
        attrs["cpu_seconds"] = cpu_seconds
    write_netcdf(xr.Dataset(attrs=attrs), path)


@pytest.fixture
def results(tmp_path):
    """A workflow's results: a warm-up, two preparations, an isotropic and a shear run (each
    with its own CPU seconds, one of an older file with its wall seconds only), a gather and a
    fit (benchmarked), and a preparation's benchmark of an older workflow."""
    simulation_output(tmp_path / "warmup/packing.nc", 9.0, 20000, 32, cpu_seconds=8.5)
    simulation_output(tmp_path / "packings/prep1/seed1.nc", 1.9, 60000, 1000, cpu_seconds=1.8)
    simulation_output(tmp_path / "packings/prep1/seed2.nc", 38.5, 70000, 1000, cpu_seconds=37.0)
    simulation_output(tmp_path / "points/point1/runs/isotropic/seed1.nc", 1.0, 25000, 1000)
    simulation_output(tmp_path / "points/point1/runs/shear/seed1.nc", 98.0, 120000, 1000, cpu_seconds=96.0)
    bench = tmp_path / "benchmarks"
    benchmark(bench / "packings/prep1/seed1.tsv", 3.0, 2.5)  # not counted twice
    benchmark(bench / "point1/seeds-1-2/gather/shear.tsv", 1.5, 1.0)
    benchmark(bench / "point1/seeds-1-2/fit.tsv", 2.0, 1.75)
    return tmp_path


def test_benchmark_files_are_read_and_missing_ones_are_none(tmp_path):
    path = tmp_path / "bench.tsv"
    path.write_text("s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load"
                    "\tcpu_time\n3.5\t0:00:03\t200\t300\t150\t160\t0\t1\t40.0\t2.25\n")
    assert read_benchmark(path) == {"s": 3.5, "cpu_time": 2.25}
    assert read_benchmark(tmp_path / "absent.tsv") is None
    assert measured_cpu(read_benchmark(path)) == 2.25 + SAMPLING_S / 2  # the interval's middle
    assert SAMPLING_S == BENCHMARK_INTERVAL_SHORT  # Snakemake's own
    # Snakemake samples every 30 s after the first 15 s: a longer job's cpu_time misses its end
    assert math.isnan(measured_cpu({"s": 23.4, "cpu_time": 6.4}))
    assert math.isnan(measured_cpu(None))


def test_job_kinds_follow_the_benchmark_paths():
    assert job_kind(Path("warmup.tsv")) == "warmup"
    assert job_kind(Path("p1/seeds-1-3/gather/isotropic.tsv")) == "gather"
    assert job_kind(Path("p1/seeds-1-3/figures.tsv")) == "figures"
    assert job_kind(Path("studies/paper/study_tables.tsv")) == "study_tables"
    assert job_kind(Path("accuracy/report.tsv")) == "accuracy report"


def test_simulations_take_their_own_cpu_seconds_and_other_jobs_their_benchmarks(results):
    rows = {row["job kind"]: row for row in timing_rows(read_jobs(results))}
    assert list(rows) == ["warmup", "prepare", "isotropic", "shear", "gather", "fit", "total"]
    assert rows["prepare"]["CPU s"] == pytest.approx(1.8 + 37.0)
    assert rows["prepare"]["jobs"] == 2 and rows["prepare"]["CPU from output files"] == 2
    assert rows["prepare"]["wall s"] == pytest.approx(1.9 + 38.5)
    assert rows["isotropic"]["CPU s"] == pytest.approx(1.0)  # an older file: its wall seconds
    assert rows["shear"]["CPU s"] == pytest.approx(96.0)
    assert rows["gather"]["CPU s"] == pytest.approx(1.0 + H)  # the last sample and half an interval
    assert rows["gather"]["CPU from output files"] == 0
    total = 8.5 + 1.8 + 37.0 + 1.0 + 96.0 + (1.0 + H) + (1.75 + H)
    assert rows["total"]["CPU s"] == pytest.approx(total)
    assert rows["total"]["jobs"] == 7
    assert rows["shear"]["CPU share"] == f"{96.0 / total:.1%}"
    assert rows["shear"]["particle-steps"] == 120000 * 1000
    assert rows["shear"]["ns per particle-step"] == pytest.approx(96.0 * 1e9 / 1.2e8)
    assert rows["prepare"]["ns per particle-step"] == pytest.approx(38.8 * 1e9 / 1.3e8)
    assert rows["warmup"]["particle-steps"] is None  # compiling kernels, not the study's physics
    assert rows["gather"]["particle-steps"] is None


def test_a_long_benchmarked_job_keeps_its_sampled_cpu_time(results):
    benchmark(results / "benchmarks/point1/seeds-1-2/figures.tsv", 50.0, 31.0)
    rows = {row["job kind"]: row for row in timing_rows(read_jobs(results))}
    assert rows["figures"]["CPU s"] == 31.0 and rows["figures"]["CPU from output files"] == 0


def test_overhead_ratio_is_the_cpu_over_the_particle_steps_at_the_bench_speed(results):
    jobs = read_jobs(results)
    steps = (60000 + 70000 + 25000 + 120000) * 1000
    jobs_cpu = sum(job.cpu_seconds for job in jobs)
    overhead = overhead_ratio(jobs, 40.0)
    assert overhead.particle_steps == steps
    assert overhead.ratio == pytest.approx(jobs_cpu / (steps * 40e-9))
    assert overhead_ratio(jobs, 40.0, workflow_cpu=300.0).ratio == pytest.approx(300.0 / (steps * 40e-9))
    with pytest.raises(ParameterError, match="--bench-ns"):
        overhead_ratio(jobs, 0.0)


def test_markdown_table_and_command(results):
    text = timings_markdown(timing_rows(read_jobs(results)))
    assert text.splitlines()[0].startswith("| job kind | jobs | CPU s | wall s | CPU share |")
    assert len(text.splitlines()) == 2 + 7
    done = subprocess.run([sys.executable, "-m", "biaxial.cli", "timings", "--results", str(results)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout == text
    done = subprocess.run([sys.executable, "-m", "biaxial.cli", "timings", "--results", str(results),
                           "--bench-ns", "40", "--workflow-cpu", "300"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    ratio = overhead_ratio(read_jobs(results), 40.0, workflow_cpu=300.0).ratio
    assert done.stdout.startswith(text) and done.stdout.rstrip().endswith(f"= {ratio:.3f}")


def test_no_output_or_benchmark_files_is_an_input_error(tmp_path):
    with pytest.raises(InputFileError, match="no simulation output or Snakemake benchmark files"):
        read_jobs(tmp_path)
    done = subprocess.run([sys.executable, "-m", "biaxial.cli", "timings", "--results", str(tmp_path)],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "benchmark files" in done.stderr
