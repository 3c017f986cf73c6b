"""`biaxial` commands in threads of one process: each thread's output in its own log, exit
codes and failures as a shell job reports them, and the files of separate processes."""

import subprocess
import sys
import threading
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from biaxial.commands.inprocess import CommandFailed, run_commands, unthrottle_local_scheduler

SMALL = ["--set", "n_particles=40", "--set", "n_samples=3"]


def prepare(seed: int, out) -> list[str]:
    return ["prepare", "--seed", str(seed), *SMALL, "--out", str(out)]


def test_two_threads_write_the_packings_of_two_processes_and_keep_their_logs_apart(tmp_path):
    seeds = (1, 2)
    errors = []

    def job(seed):
        try:
            run_commands([prepare(seed, tmp_path / f"thread{seed}.nc")], tmp_path / f"seed{seed}.log",
                         f"prepare failed for seed {seed}")
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=job, args=(seed,)) for seed in seeds]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    for seed in seeds:
        log = (tmp_path / f"seed{seed}.log").read_text()
        assert f"(seed {seed})" in log and f"thread{seed}.nc" in log
        assert f"(seed {3 - seed})" not in log
        subprocess.run([sys.executable, "-m", "biaxial.cli", *prepare(seed, tmp_path / f"process{seed}.nc")],
                       check=True, capture_output=True)
        with xr.open_dataset(tmp_path / f"thread{seed}.nc") as threaded, \
                xr.open_dataset(tmp_path / f"process{seed}.nc") as alone:
            assert set(threaded.data_vars) == set(alone.data_vars)
            for name in threaded.data_vars:
                np.testing.assert_array_equal(threaded[name].values, alone[name].values)
            assert 0 < threaded.attrs["cpu_seconds"] and 0 < threaded.attrs["wall_seconds"]


def test_a_failing_command_raises_with_stage_exit_code_log_and_its_error(tmp_path, capsys):
    log = tmp_path / "logs" / "seed3.log"
    commands = [prepare(-1, tmp_path / "never.nc"), prepare(1, tmp_path / "skipped.nc")]
    with pytest.raises(CommandFailed) as failed:
        run_commands(commands, log, "prepare failed for packing abc, seed 3")
    first, *tail = str(failed.value).splitlines()
    assert first == f"prepare failed for packing abc, seed 3 (exit 2); log: {log}"
    assert tail == ["biaxial prepare: error: --seed must be >= 0, got -1"]
    assert not (tmp_path / "skipped.nc").exists()  # the commands after a failure do not run
    assert capsys.readouterr().err == ""  # the error went to the log only


def test_an_argument_error_is_exit_code_2_in_the_log(tmp_path):
    log = tmp_path / "run.log"
    with pytest.raises(CommandFailed, match=r"\(exit 2\)"):
        run_commands([["run", "--protocol", "shear"]], log, "run failed")
    assert "the following arguments are required: --packing, --out" in log.read_text()


def fake_workflow(local_exec: bool):
    limiter = object()
    return SimpleNamespace(local_exec=local_exec,
                           scheduler=SimpleNamespace(job_rate_limiter=limiter)), limiter


def test_a_local_run_loses_the_job_rate_limiter_and_a_cluster_run_keeps_it():
    local, _ = fake_workflow(local_exec=True)
    unthrottle_local_scheduler(local)
    assert local.scheduler.job_rate_limiter is None
    cluster, limiter = fake_workflow(local_exec=False)
    unthrottle_local_scheduler(cluster)
    assert cluster.scheduler.job_rate_limiter is limiter
    unthrottle_local_scheduler(SimpleNamespace(local_exec=True))  # no scheduler: left alone


SCHEDULED = """
import threading
onstart:
    from biaxial.commands.inprocess import unthrottle_local_scheduler
    unthrottle_local_scheduler(workflow)
rule all:
    input: expand("out/{i}.txt", i=range(20))
rule one:
    output: "out/{i}.txt"
    run:
        with open(output[0], "w") as threads:
            threads.write(str(threading.active_count()))
"""


def test_snakemakes_timer_threads_do_not_pile_up_while_jobs_wait_for_a_core(tmp_path):
    # 20 jobs on one core, each writing the threads alive: with the limiter each job finished
    # while others wait leaves another wake-up timer thread running (some 12 by the last
    # jobs); without it only Snakemake's own
    (tmp_path / "Snakefile").write_text(SCHEDULED)
    done = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "1",
                           "--force-use-threads"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    alive = [int(path.read_text()) for path in (tmp_path / "out").iterdir()]
    assert len(alive) == 20 and max(alive) <= 3
