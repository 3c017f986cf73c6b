"""The benchmark's bookkeeping: measurement share, start-up beyond a bare interpreter."""

import pytest

from biaxial.dem.bench import BenchResult, StartupBench, time_startup


def test_measurement_share_is_the_median_of_measuring_over_stepping():
    result = BenchResult(n_particles=1000, steps=100, seconds=(1.1, 2.2, 1.2),
                         measure_seconds=(0.1, 0.2, 0.4))
    assert result.measurement_share == pytest.approx(0.1)  # 0.1/1.0, 0.2/2.0, 0.4/0.8
    assert result.ns_per_particle_step[1] == pytest.approx(1.2e9 / 1e5)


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
