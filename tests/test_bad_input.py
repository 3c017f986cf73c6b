"""Bad input to the command line and the workflow: one line naming the key or the file, the
documented exit code, and nothing simulated, allocated or written before the check."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from biaxial.errors import InputFileError, OutputFileError, ParameterError
from cli_runner import run_cli

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "config" / "smoke.yaml"


def one_error_line(capsys, command: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"biaxial {command}: error: ")
    return err[0]


@pytest.fixture
def no_simulation(monkeypatch):
    """Any preparation or run fails the test: the checks must come first."""
    from biaxial.dem import protocols, state

    def not_reached(*args, **kwargs):
        raise AssertionError("a simulation started before the input was checked")

    for module, name in ((protocols, "prepare"), (protocols, "run_protocol"), (state, "random_state")):
        monkeypatch.setattr(module, name, not_reached)


def test_a_hundred_million_discs_exit_2_in_one_line_before_anything_is_allocated(tmp_path, monkeypatch,
                                                                                  capsys, no_simulation):
    code = run_cli(monkeypatch, ["prepare", "--seed", "1", "--set", "n_particles=100000000",
                                 "--out", str(tmp_path / "p.nc")])
    assert code == ParameterError.exit_code == 2
    line = one_error_line(capsys, "prepare")
    assert "'n_particles': 100000000 is greater than the maximum of 200000" in line
    assert list(tmp_path.iterdir()) == []


def test_an_existing_folder_as_out_fails_before_the_preparation(tmp_path, monkeypatch, capsys, no_simulation):
    (tmp_path / "existdir").mkdir()
    code = run_cli(monkeypatch, ["prepare", "--seed", "1", "--out", str(tmp_path / "existdir")])
    assert code == OutputFileError.exit_code == 5
    assert one_error_line(capsys, "prepare").endswith("existdir': it is a folder")


@pytest.mark.parametrize(("packing", "kind"), [("folder", "is a folder, not a file"),
                                                ("/dev/null", "is not a regular file")])
def test_a_folder_or_a_device_as_packing_is_named_for_what_it_is(tmp_path, monkeypatch, capsys,
                                                                   no_simulation, packing, kind):
    (tmp_path / "folder").mkdir()
    code = run_cli(monkeypatch, ["run", "--protocol", "shear", "--packing", str(tmp_path / packing),
                                 "--out", str(tmp_path / "run.nc")])
    assert code == InputFileError.exit_code == 2
    assert f"packing file '{tmp_path / packing}' {kind}" in one_error_line(capsys, "run")


def test_gather_of_a_file_that_is_no_netcdf_is_one_line_without_the_readers_advice(tmp_path, monkeypatch, capsys):
    (tmp_path / "seed1.nc").write_text("not a run\n")
    code = run_cli(monkeypatch, ["gather", "--out", str(tmp_path / "ens.nc"), str(tmp_path / "seed1.nc")])
    assert code == InputFileError.exit_code
    line = one_error_line(capsys, "gather")
    assert "is not a readable netCDF file" in line and "engine" not in line and "http" not in line
    assert not (tmp_path / "ens.nc").exists()


# --- the workflow's config ---------------------------------------------------------------------


def dry_run(workdir: Path, configfile: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "-n", "-s", str(REPO / "Snakefile"), "-d", str(workdir),
           "--configfile", str(configfile)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=workdir)


def config_line(result: subprocess.CompletedProcess) -> str:
    assert result.returncode != 0
    lines = [line for line in (result.stdout + result.stderr).splitlines() if line.startswith("config: ")]
    assert lines, result.stdout + result.stderr
    return lines[0]


def test_a_hundred_thousand_seeds_stop_the_workflow_before_its_dag(tmp_path):
    config = yaml.safe_load(SMOKE.read_text())
    config["seeds"] = 100_000
    path = tmp_path / "seeds.yaml"
    path.write_text(yaml.safe_dump(config))
    line = config_line(dry_run(tmp_path, path))
    assert line == "config: seeds: 100000 seeds, above the workflow's bound of 10000 per seed set"
    assert not (tmp_path / "results").exists()


def test_a_study_given_twice_in_the_workflow_config_is_named_with_its_lines(tmp_path):
    text = SMOKE.read_text().replace("studies:\n  smoke: {}", "studies:\n  tiny: {}\n  other: {k: 5000}\n  tiny: {k: 2000}")
    path = tmp_path / "twice.yaml"
    path.write_text(text)
    first = text.splitlines().index("  tiny: {}") + 1
    line = config_line(dry_run(tmp_path, path))
    assert line.startswith(f"config: config file '{path}' is not valid YAML: line {first + 2}, column 3: ")
    assert line.endswith(f"duplicate key 'tiny' (first given on line {first})")
