"""Bad input to the command line and the workflow: one line naming the key or the file, the
documented exit code, and nothing simulated, allocated or written before the check."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from biaxial.errors import InputFileError, OutputFileError, ParameterError
from cli_runner import run_cli
from engine_settings import random_start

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
    from biaxial.dem import protocols

    def not_reached(*args, **kwargs):
        raise AssertionError("a simulation started before the input was checked")

    for name in ("prepare", "run_protocol"):
        monkeypatch.setattr(protocols, name, not_reached)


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


# --- degenerate packings ---------------------------------------------------------------------


def brute_force_centre_inside(x, y, r, Lx, Ly) -> int:
    """Pairs whose centre distance (minimum image) is below the larger radius, all pairs tried."""
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    dx -= Lx * np.rint(dx / Lx)
    dy -= Ly * np.rint(dy / Ly)
    inside = np.hypot(dx, dy) < np.maximum(r[:, None], r[None, :])
    return int(np.triu(inside, 1).sum())


def dilute_state(n: int, seed: int):
    from biaxial import params

    return random_start(params.validate({"n_particles": n, "prepare.packing_fraction": 0.4}), seed)


@pytest.mark.parametrize("seed", range(6))
def test_discs_piled_up_are_found_as_a_brute_force_search_finds_them(seed):
    from biaxial.dem.state import make_state, piled_up_discs

    state = dilute_state(300, seed)
    rng = np.random.default_rng(seed)
    x, y = state.x.copy(), state.y.copy()
    planted = rng.integers(0, 4)  # some pairs moved onto one another, some across the box edge
    for k in range(planted):
        i, j = 2 * k, 2 * k + 1
        x[i] = rng.choice([0.001, state.Lx - 0.001, rng.uniform(0, state.Lx)]) if k % 2 else x[i]
        x[j] = np.mod(x[i] + rng.uniform(-0.5, 0.5) * state.r[j], state.Lx)
        y[j] = y[i]
    moved = make_state(x, y, state.vx, state.vy, state.r, state.Lx, state.Ly, 20.0)
    expected = brute_force_centre_inside(x, y, state.r, state.Lx, state.Ly)
    assert (expected > 0) == (planted > 0)
    found = piled_up_discs(moved)
    assert (found is None) == (expected == 0)
    if found is not None:
        assert found.endswith(f"{expected} such pairs")


def write_packing(path: Path, x, y, r, Lx, Ly):
    from biaxial import params
    from biaxial.dem.state import make_state, packing_dataset
    from biaxial.files import write_netcdf

    p = params.validate({"n_particles": len(x)})
    zeros = np.zeros(len(x))
    with np.errstate(invalid="ignore", divide="ignore"):  # the zero box of one case
        write_netcdf(packing_dataset(make_state(x, y, zeros, zeros, r, Lx, Ly, p["density"]),
                                     {**p, "seed": 1}), path)
    return p


@pytest.mark.parametrize("case", ["one point", "heavy overlap", "nan", "zero radius", "zero box"])
def test_a_degenerate_packing_is_refused_when_read_before_any_run(tmp_path, monkeypatch, capsys,
                                                                   no_simulation, case):
    state = dilute_state(200, 1)
    x, y, r, Lx = state.x.copy(), state.y.copy(), state.r.copy(), state.Lx
    if case == "one point":
        x[:], y[:] = 0.01, 0.01
    elif case == "heavy overlap":
        x[1], y[1] = x[0] + 0.2 * r[0], y[0]
    elif case == "nan":
        x[5] = np.nan
    elif case == "zero radius":
        r[3] = 0.0
    else:
        Lx = 0.0
    path = tmp_path / "packing.nc"
    write_packing(path, x, y, r, Lx, state.Ly)
    code = run_cli(monkeypatch, ["run", "--protocol", "shear", "--packing", str(path),
                                 "--set", "n_particles=200", "--out", str(tmp_path / "run.nc")])
    assert code == InputFileError.exit_code
    line = one_error_line(capsys, "run")
    expected = {"one point": "discs piled up", "heavy overlap": "the centre of one inside the other",
                "nan": "non-finite", "zero radius": "non-positive radii", "zero box": "non-positive box"}[case]
    assert f"packing file '{path}'" in line and expected in line
    assert not (tmp_path / "run.nc").exists()


def test_a_packing_of_discs_that_only_touch_is_read():
    from biaxial.dem.state import make_state, piled_up_discs

    state = dilute_state(200, 2)
    x, y = state.x.copy(), state.y.copy()
    x[1], y[1] = x[0] + 1.01 * max(state.r[0], state.r[1]), y[0]  # overlapping, centres outside
    assert brute_force_centre_inside(x, y, state.r, state.Lx, state.Ly) == 0
    assert piled_up_discs(make_state(x, y, state.vx, state.vy, state.r, state.Lx, state.Ly, 20.0)) is None


def test_a_path_beyond_the_fitted_two_is_bounded_before_its_packing_is_read(tmp_path, monkeypatch, capsys,
                                                                              no_simulation):
    from biaxial.dem import state as state_module

    def not_read(*args, **kwargs):
        raise AssertionError("the packing's state was made before the path was checked")

    state = dilute_state(200, 3)
    path = tmp_path / "packing.nc"
    write_packing(path, state.x, state.y, state.r, state.Lx, state.Ly)
    monkeypatch.setattr(state_module, "packing_state", not_read)
    code = run_cli(monkeypatch, ["run", "--protocol", "cyclic", "--packing", str(path), "--set", "n_particles=200",
                                 "--set", "cyclic.cycles=1000", "--set", "cyclic.duration=20",
                                 "--out", str(tmp_path / "run.nc")])
    assert code == ParameterError.exit_code
    assert "parameter 'cyclic.duration': the cyclic path takes" in one_error_line(capsys, "run")


def test_a_json_config_is_checked_as_json_tabs_and_all(tmp_path):
    import json

    config = yaml.safe_load(SMOKE.read_text())
    path = tmp_path / "config.json"
    path.write_text(json.dumps(config, indent="\t"))  # valid JSON, not valid YAML (tabs)
    result = dry_run(tmp_path, path)
    assert result.returncode == 0, result.stdout + result.stderr
    text = json.dumps(config, indent="\t").replace('"seeds": 3', '"seeds": 3,\n\t"seeds": 4')
    path.write_text(text)
    assert config_line(dry_run(tmp_path, path)) == f"config: config file '{path}': duplicate key 'seeds'"


def test_a_study_another_config_made_is_not_repointed_by_a_second_config(tmp_path):
    config = yaml.safe_load(SMOKE.read_text())
    first, second = tmp_path / "first.yaml", tmp_path / "second.yaml"
    first.write_text(yaml.safe_dump(config))
    second.write_text(yaml.safe_dump({**config, "seeds": 2}))
    record = tmp_path / "results" / "studies" / "smoke" / "study.yaml"
    record.parent.mkdir(parents=True)
    made = {"config": str(first), "seed_set": "seeds-1-3", "points": {"base": "p-other"}}
    record.write_text(yaml.safe_dump(made))
    line = config_line(dry_run(tmp_path, second))
    assert line.startswith(f"config: study 'smoke': results/studies/smoke holds the study of {first} "
                           f"(seeds-1-3); this config ({second}, seeds-1-2) gives it other points or seeds")
    assert dry_run(tmp_path, first).returncode == 0  # its own config may change it: a sweep edited
