"""The benchmark's bookkeeping: measurement share, start-up beyond a bare interpreter, the
workflow's CPU time."""

import pytest
import yaml

from biaxial.dem.bench import (
    BenchResult,
    StartupBench,
    default_snakefile,
    small_config,
    time_startup,
    time_workflow,
)
from biaxial.report.timings import read_jobs


def test_measurement_share_is_the_median_of_measuring_over_stepping():
    result = BenchResult(n_particles=1000, steps=100, seconds=(1.1, 2.2, 1.2),
                         measure_seconds=(0.1, 0.2, 0.4))
    assert result.measurement_share == pytest.approx(0.1)  # 0.1/1.0, 0.2/2.0, 0.4/0.8
    assert result.ns_per_particle_step[1] == pytest.approx(1.2e9 / 1e5)


def test_cpu_ns_is_the_median_of_the_repeats_cpu_time():
    result = BenchResult(n_particles=1000, steps=100, seconds=(1.1, 2.2, 1.2),
                         measure_seconds=(0.1, 0.2, 0.4), cpu_seconds=(1.0, 0.9, 2.0))
    assert result.cpu_ns_per_particle_step == pytest.approx(1.0e9 / 1e5)


def test_the_small_config_gives_every_study_the_seeds_and_keeps_the_rest():
    config = {"parameters": {"k": 1.0}, "seeds": 100, "fit": {"n_bootstrap": 5},
              "studies": {"paper": {}, "few": {"seeds": [1, 3], "k": [2.0]}, "empty": None}}
    assert small_config(config, 4) == {"parameters": {"k": 1.0}, "seeds": 4, "fit": {"n_bootstrap": 5},
                                       "studies": {"paper": {}, "few": {"k": [2.0]}, "empty": {}}}


def test_startup_is_beyond_the_bare_interpreter_and_the_simulation():
    bench = StartupBench(bare=(0.05, 0.04, 0.06),
                         commands={"run": ((1.0, 0.2), (0.9, 0.1), (2.0, 0.1))})
    assert bench.startup("run") == pytest.approx(0.9 - 0.1 - 0.05)


def test_startup_of_real_processes():
    bench = time_startup(1)
    assert set(bench.commands) == {"prepare", "run"}
    for name, ((total, inside),) in bench.commands.items():
        assert 0.0 < inside < total, name
        assert bench.startup(name) > 0.0


@pytest.mark.slow
def test_the_workflow_cpu_holds_its_simulations_threads(tmp_path):
    smoke = yaml.safe_load((default_snakefile().parent / "config" / "smoke.yaml").read_text())
    run = time_workflow(default_snakefile(), small_config(smoke, 1), tmp_path, cores=1)
    simulations = [job for job in read_jobs(run.results) if job.from_output]
    assert {job.kind for job in simulations} == {"warmup", "prepare", "isotropic", "shear"}
    # the process tree's CPU time counts the simulations that ran in Snakemake's threads
    assert run.cpu_seconds > sum(job.cpu_seconds for job in simulations) > 0
    assert run.wall_seconds > 0


def test_the_engine_on_several_threads_at_once_is_the_median_of_each_threads_own_figure(monkeypatch):
    import threading
    from types import SimpleNamespace

    from biaxial.commands import bench as bench_command
    from biaxial.dem import bench

    barrier = threading.Barrier(3)  # all three benches must run at the same time
    figures = iter([30.0, 10.0, 20.0])
    lock = threading.Lock()

    def one_bench(settings, shear, seed, tilings, steps, repeats):
        barrier.wait(timeout=10)
        with lock:
            return [SimpleNamespace(cpu_ns_per_particle_step=next(figures))]

    monkeypatch.setattr(bench, "run_benchmark", one_bench)
    assert bench_command.concurrent_cpu_ns(None, None, 1, 10, 1, 3) == 20.0
