"""A quasi-static step larger than every sample interval: one increment per interval, said in
the run's attributes, not an error about a default the user did not set."""

import pytest

from biaxial.files import read_netcdf
from cli_runner import run_cli

SMALL = ["--set", "n_particles=64"]


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    path = tmp_path_factory.mktemp("qs") / "packing.nc"
    with pytest.MonkeyPatch.context() as monkeypatch:
        assert run_cli(monkeypatch, ["prepare", "--seed", "1", *SMALL, "--out", str(path)]) == 0
    return path


@pytest.mark.parametrize(("settings", "increments", "said"), [
    # 100 intervals of a 0.01 ramp are at most 1.6e-4 apart, below the default step 2e-4
    (["shear.strain=0.01", "n_samples=101"], 100,
     "one per sample interval: every sample interval is smaller than quasistatic.strain_step"),
    # 4 intervals of a 0.002 ramp: the middle two 7.1e-4 apart, 4 increments of the step each
    (["shear.strain=0.002", "n_samples=5"], 4 + 4 + 2 + 2,
     "up to 4 per sample interval, each at most quasistatic.strain_step"),
])
def test_the_run_says_how_its_increments_split_the_sample_intervals(packing, tmp_path, monkeypatch,
                                                                     settings, increments, said):
    out = tmp_path / "run.nc"
    options = [item for setting in ["loading=quasistatic", *settings] for item in ("--set", setting)]
    assert run_cli(monkeypatch, ["run", "--protocol", "shear", "--packing", str(packing), *SMALL,
                                 *options, "--out", str(out)]) == 0
    _, attrs = read_netcdf(out, "run")
    assert attrs["quasistatic_increments"] == said
    assert attrs["n_increments"] == increments
