"""The LAMMPS files of ``tools/compare_lammps.py`` against the engine's own run of the same ramp.

Without LAMMPS: the data file parsed back holds the packing's discs and masses, the input's
formulas (evaluated here) give the engine's box path and sample steps, and the contact law,
damping, step and skin numbers round-trip. With ``lmp`` on PATH: a short ramp in LAMMPS
follows the engine's stress path.
"""

from __future__ import annotations

import importlib.util
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from biaxial.dem import scales
from biaxial.dem.box import preset_path
from biaxial.dem.protocols import RampSchedule
from biaxial.dem.state import packing_dataset, packing_state
from biaxial.files import read_packing_file, write_netcdf
from engine_settings import engine, run_path

REPO = Path(__file__).resolve().parents[2]
SHORT = ["shear.duration=0.02", "n_samples=21"]  # 1535 steps


def _load_tool():
    spec = importlib.util.spec_from_file_location("compare_lammps", REPO / "tools" / "compare_lammps.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


tool = _load_tool()


@pytest.fixture(scope="module")
def packing_file(tmp_path_factory, small_packing, small_params):
    """The prepared 200-disc packing as ``biaxial prepare`` writes it."""
    path = tmp_path_factory.mktemp("lammps") / "packing.nc"
    write_netcdf(packing_dataset(small_packing.state, {**small_params, "seed": 11}), path,
                 title="packing for the LAMMPS comparison")
    return path


@pytest.fixture(scope="module")
def case(packing_file):
    return tool.shear_case(packing_file, SHORT)


def parse_data_file(text: str) -> dict:
    """Header counts, box and the Atoms and Velocities sections of a LAMMPS data file."""
    lines = text.splitlines()
    out = {"atoms": int(next(line.split()[0] for line in lines if line.endswith(" atoms")))}
    for axis in "xyz":
        lo, hi = next(line.split()[:2] for line in lines if line.endswith(f"{axis}lo {axis}hi"))
        out[f"L{axis}"] = float(hi) - float(lo)
        out[f"{axis}lo"] = float(lo)

    def section(name: str) -> np.ndarray:
        start = next(i for i, line in enumerate(lines) if line.split("#")[0].strip() == name) + 2
        rows = []
        for line in lines[start:]:
            if not line.strip():
                break
            rows.append([float(f) for f in line.split()])
        return np.array(rows)

    out["Atoms"] = section("Atoms")
    out["Velocities"] = section("Velocities")
    return out


def script_lines(script: str, command: str) -> list[list[str]]:
    """The arguments of every line of ``script`` that starts with ``command``."""
    return [line.split()[1:] for line in script.splitlines() if line.split()[:1] == [command]]


def lammps_variables(script: str) -> dict[str, str]:
    return {m[1]: m[2] for m in re.finditer(r'^variable (\w+) equal "(.*)"$', script, re.MULTILINE)}


def evaluate(name: str, variables: dict[str, str], step: np.ndarray) -> np.ndarray:
    """An equal-style LAMMPS variable as a function of the timestep, by LAMMPS's rules for the
    operators and functions the script uses (v_ references, PI, round = half away from 0,
    ternary(x, y, z) = y if x else z)."""
    namespace = {"step": step, "PI": math.pi, "cos": np.cos, "sin": np.sin, "exp": np.exp,
                 "floor": np.floor, "round": lambda x: np.floor(np.asarray(x) + 0.5),
                 "ternary": lambda x, y, z: np.where(np.asarray(x) != 0, y, z)}
    formula = variables[name]
    for _ in range(len(variables)):  # references of references
        formula = re.sub(r"v_(\w+)", lambda m: f"({variables[m[1]]})", formula)
    assert "v_" not in formula and "^" not in formula
    return np.asarray(eval(formula, {"__builtins__": {}}, namespace), dtype=float)  # noqa: S307


def thermo_steps(variables: dict[str, str], n_steps: int) -> np.ndarray:
    """The steps ``thermo v_next`` writes: the first, each value of ``next`` at the last
    written step while it lies within the run, and the last step."""
    steps = [0]
    while True:
        following = int(evaluate("next", variables, np.array(float(steps[-1]))))
        assert following > steps[-1], "thermo v_next must move forward"
        if following >= n_steps:
            break
        steps.append(following)
    return np.array([*steps, n_steps])


def test_data_file_holds_the_packing_discs_and_their_masses(case, packing_file, small_params):
    script = tool.input_script(case)
    data = parse_data_file(tool.data_file(case, "test"))
    state = packing_state(read_packing_file(packing_file), engine(small_params).discs)
    order = np.argsort(state.ids)
    atoms, velocities = data["Atoms"], data["Velocities"]
    assert data["atoms"] == state.n == atoms.shape[0] == velocities.shape[0] == 200
    assert (data["Lx"], data["Ly"], data["xlo"], data["ylo"]) == (state.Lx, state.Ly, 0.0, 0.0)
    assert np.array_equal(atoms[:, 0], np.arange(1, 201)) and np.array_equal(velocities[:, 0], atoms[:, 0])
    assert np.all(atoms[:, 1] == 1) and np.all(atoms[:, 6] == 0) and np.all(velocities[:, 3:] == 0)
    assert np.array_equal(atoms[:, 2] / 2, state.r[order])
    assert np.array_equal(atoms[:, 4], np.mod(state.x[order], state.Lx))
    assert np.array_equal(atoms[:, 5], np.mod(state.y[order], state.Ly))
    assert np.array_equal(velocities[:, 1], state.vx[order])
    assert np.array_equal(velocities[:, 2], state.vy[order])
    assert data["Lz"] >= atoms[:, 2].max()  # a 2D box still holds the discs in z
    # LAMMPS's disc mass (set density/disc rho: rho pi r^2) is the engine's
    (settings,) = script_lines(script, "set")
    assert settings[:3] == ["group", "all", "density/disc"]
    assert script.index("read_data") < script.index("set group all density/disc")
    mass = float(settings[3]) * math.pi * (atoms[:, 2] / 2) ** 2
    np.testing.assert_allclose(mass, 1.0 / state.inv_mass[order], rtol=1e-14)


def test_contact_law_damping_step_and_skin_round_trip(case, small_params):
    script = tool.input_script(case)
    p = small_params
    pair = script_lines(script, "pair_coeff")[0]
    assert pair[:2] == ["*", "*"] and pair[2] == "hooke"
    assert (float(pair[3]), float(pair[4])) == (p["k"], p["gamma_p"])
    assert pair[5:] == ["tangential", "linear_nohistory", "0.0", "0.0", "damping", "velocity"]
    assert script_lines(script, "pair_style") == [["granular"]]
    viscous = [f for f in script_lines(script, "fix") if f[2] == "viscous"]
    assert len(viscous) == 1 and float(viscous[0][3]) == p["gamma_b"]
    duration = 0.02
    n_steps = math.ceil(duration / scales.time_step(p) - 1e-9)
    assert script_lines(script, "run") == [[str(n_steps)]]
    assert float(script_lines(script, "timestep")[0][0]) == duration / n_steps
    assert duration / n_steps <= scales.time_step(p) < duration / (n_steps - 1)
    assert float(script_lines(script, "neighbor")[0][0]) == pytest.approx(p["verlet_skin"] * p["r_min"], rel=1e-15)
    assert script_lines(script, "neigh_modify") == [["every", "1", "delay", "0", "check", "yes"]]
    assert script_lines(script, "dimension") == [["2"]]
    assert [f[2] for f in script_lines(script, "fix")][-1] == "enforce2d"
    assert script_lines(script, "compute") == [["stress", "all", "pressure", "NULL", "virial"]]


def test_box_path_of_the_input_is_the_engines(case, packing_file, small_params):
    """fix deform sets the box at the end of step n, after its forces: the variables give there
    the box the engine's step n + 1 reaches (its run's box at the samples), L0 exp(-+gamma_max)
    from the last step but one, and rates that are the derivatives of the lengths."""
    script = tool.input_script(case)
    variables = lammps_variables(script)
    deform = [f for f in script_lines(script, "fix") if f[2] == "deform"]
    assert deform == [["box", "all", "deform", "1", "x", "variable", "v_dLx", "v_vLx",
                       "y", "variable", "v_dLy", "v_vLy", "remap", "x"]]
    n = case.ramp.n_steps
    steps = np.arange(n + 1, dtype=float)
    Lx0, Ly0 = case.state.Lx, case.state.Ly
    Lx = Lx0 + evaluate("dLx", variables, steps)  # the box after step 0..n
    Ly = Ly0 + evaluate("dLy", variables, steps)
    gamma_max = small_params["shear.strain"]
    np.testing.assert_allclose([Lx[-2:], Ly[-2:]], [[Lx0 * math.exp(-gamma_max)] * 2,
                                                    [Ly0 * math.exp(gamma_max)] * 2], rtol=1e-15)
    state = packing_state(read_packing_file(packing_file), engine(case.p).discs)
    run, _ = run_path(state, case.p, "shear")
    after = case.ramp.sample_steps[1:] - 1  # the LAMMPS step that sets the box of each sample step
    assert run["Lx"][0] == Lx0 and run["Ly"][0] == Ly0
    np.testing.assert_allclose(Lx[after], run["Lx"][1:], rtol=2e-16, atol=0)
    np.testing.assert_allclose(Ly[after], run["Ly"][1:], rtol=2e-16, atol=0)
    dt = case.ramp.dt
    for axis, lengths in (("x", Lx), ("y", Ly)):
        rate = evaluate(f"vL{axis}", variables, steps)
        central = (lengths[2:-1] - lengths[:-3]) / (2 * dt)
        np.testing.assert_allclose(rate[1:-2], central, rtol=1e-4, atol=1e-9 * np.abs(rate).max())


@pytest.mark.parametrize("n_steps,n_samples", [(1535, 11), (122791, 201), (5, 3), (300, 201), (1001, 201)])
def test_thermo_writes_at_the_engines_sample_steps(case, n_steps, n_samples):
    """Including grids with ties k h = j + 1/2 (5 steps, 3 samples: numpy's rint gives step 2)."""
    dt = 1e-5
    ramp = RampSchedule.for_ramp(n_steps * dt, dt, n_samples)
    assert ramp.n_steps == n_steps
    grid = tool.ShearCase(state=case.state, p=case.p, ramp=ramp)
    variables = lammps_variables(tool.input_script(grid))
    assert script_lines(tool.input_script(grid), "thermo") == [["v_next"]]
    assert np.array_equal(thermo_steps(variables, n_steps), ramp.sample_steps)


def test_log_rows_are_the_thermo_block():
    header = " ".join(tool.THERMO_COLUMNS)
    log = "\n".join(["LAMMPS (22 Jul 2025)", "   " + header,
                     "0 100 100 1 1", "WARNING: something harmless", "5 103 99 0.99 1.01",
                     "10 104 96 0.98 1.02", "Loop time of 1 on 1 procs", "12 0 0 0 0"])
    rows = tool.lammps_samples(log)
    assert rows["step"].tolist() == [0, 5, 10]
    assert rows["sigma_xx"].tolist() == [100, 103, 104] and rows["Ly"].tolist() == [1, 1.01, 1.02]
    with pytest.raises(ValueError, match="no thermo rows"):
        tool.lammps_samples("LAMMPS (22 Jul 2025)\nERROR: Unknown keyword\n")


def test_stress_deviation_over_the_ramp_the_initial_slope_and_the_plateau():
    """sigma_v = (sxx + syy)/2, tau = (sxx - syy)/2; the windows of ``biaxial fit``'s defaults:
    |gamma| <= 2e-3 and 0.05-0.08 of gamma_max = 0.1."""
    gamma = np.array([0.0, 0.001, 0.003, 0.055, 0.07, 0.1])
    engine = {"sigma_xx": np.array([100, 102, 104, 110, 110, 108.0]),
              "sigma_yy": np.array([100, 98, 96, 90, 92, 92.0])}  # sigma_v 100 (101 at 0.07), tau 0 2 4 10 9 8
    lammps = {"sigma_xx": np.array([100, 102.2, 104, 112, 109, 108.0]),
              "sigma_yy": np.array([100, 98, 97, 90, 91, 92.0])}  # sigma_v 100 100.1 100.5 101 100 100
    deviation = tool.stress_deviation(engine, lammps, gamma)
    assert deviation["sigma_v"] == pytest.approx(1 / 100) and deviation["tau"] == pytest.approx(1 / 10)
    assert deviation["sigma_v_small"] == pytest.approx(0.1 / 100)
    assert deviation["tau_small"] == pytest.approx(0.1 / 2)
    assert deviation["ratio_engine"] == pytest.approx((10 / 100 + 9 / 101) / 2)
    assert deviation["ratio_lammps"] == pytest.approx((11 / 101 + 9 / 100) / 2)


def test_missing_lmp_is_named_in_one_line(packing_file, capsys):
    code = tool.main([str(packing_file), "--lmp", "lmp-that-is-not-installed", "--repeats", "1"])
    err = capsys.readouterr().err.strip()
    assert code == 1 and "\n" not in err
    assert "'lmp-that-is-not-installed' not found" in err and "pip install lammps" in err


def test_a_timed_process_reports_its_cpu_time_and_its_failure(tmp_path):
    busy = tool.timed([sys.executable, "-c", "sum(range(3_000_000))"], tmp_path, tool.single_thread_env())
    idle = tool.timed([sys.executable, "-c", "import time; time.sleep(0.3)"], tmp_path, tool.single_thread_env())
    # by construction on any machine, idle or busy: both start an interpreter, the busy one
    # adds a loop's CPU time; a one-thread process that sleeps 0.3 s has 0.3 s of wall time
    # in which it uses no CPU
    assert busy.cpu > idle.cpu > 0.0
    assert idle.wall >= 0.3 and idle.cpu < idle.wall - 0.25
    with pytest.raises(RuntimeError, match=r"exited with code 3: the last line$"):
        tool.timed([sys.executable, "-c", "import sys; print('first', file=sys.stderr); "
                    "print('the last line', file=sys.stderr); sys.exit(3)"], tmp_path, tool.single_thread_env())


def test_quasistatic_loading_is_refused(packing_file, tmp_path, capsys):
    code = tool.main([str(packing_file), "--set", "loading=quasistatic", "--write", str(tmp_path / "w")])
    assert code == 2 and "'loading'" in capsys.readouterr().err
    assert not (tmp_path / "w").exists()


@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (lmp) not installed: pip install lammps")
def test_lammps_follows_the_engines_stress_on_a_short_ramp(case, packing_file, tmp_path):
    """1535 steps of a 200-disc packing sheared to gamma 0.1 in 0.02 s (80 times the default
    rate). The two differ by the affine part of the contact damping, the damping forces in
    LAMMPS's virial and the order of drift and box map within a step. Measured: sigma_v
    within 8.4e-4 and tau within 2.8e-3 of its largest value over the ramp, both within 2e-5
    over the initial slope's window (|gamma| <= 2e-3); the bounds hold these with a margin
    that a 3D mass or the box one step behind (fix deform without the shift) exceed."""
    tool.write_case(case, tmp_path, "test")
    subprocess.run(["lmp", "-in", tool.INPUT_NAME, "-log", tool.LOG_NAME, "-screen", "none"],
                   cwd=tmp_path, check=True, env=tool.single_thread_env(), timeout=60)
    lammps = tool.lammps_samples((tmp_path / tool.LOG_NAME).read_text())
    assert np.array_equal(lammps["step"], case.ramp.sample_steps)
    state = packing_state(read_packing_file(packing_file), engine(case.p).discs)
    run, _ = run_path(state, case.p, "shear")
    # the engine's box after each step; after step 0 the thermo writes the box of the next step
    Lx, Ly = preset_path("shear", case.p).box_lengths(case.state.Lx, case.state.Ly,
                                                      np.arange(case.ramp.n_steps + 1) * case.ramp.dt)
    following = np.minimum(case.ramp.sample_steps + 1, case.ramp.n_steps)
    following[0] = 0
    np.testing.assert_allclose([lammps["Lx"], lammps["Ly"]], [Lx[following], Ly[following]], rtol=1e-15)
    deviation = tool.stress_deviation({"sigma_xx": run["sigma_xx"], "sigma_yy": run["sigma_yy"]},
                                      lammps, run["gamma"])
    assert deviation["sigma_v"] < 5e-3 and deviation["tau"] < 5e-3
    assert deviation["sigma_v_small"] < 1e-5 and deviation["tau_small"] < 1e-4
    assert abs(deviation["ratio_lammps"] - deviation["ratio_engine"]) < 5e-3 * deviation["ratio_engine"]
